/* Blocks world with successor state axioms: the same transition system and instance as
 * blocks_effects.sc (see there for the picture).
 *
 * shortest plan: 5 actions
 *   move(d,table) move(c,table) move(b,c) move(a,b) move(d,a)
 */

include "blocks_decls.sc".

% The same precondition as in blocks_effects.sc, written with forall.
poss(move(X, Y), S) <->
    X != Y & ~on(X, Y, S) &
    (forall Z: block. ~on(Z, X, S)) &
    (Y = table | forall Z: block. ~on(Z, Y, S)).

% X is on Y after A iff A put it there, or it was there and A did not move X.
on(X, Y, do(A, S)) <-> A = move(X, Y) | on(X, Y, S) & ~exists Z: place. A = move(X, Z).

% The initial situation as facts about s0 (everything not listed is false).
on(c, a, s0).
on(d, c, s0).
on(a, table, s0).
on(b, table, s0).

% Several goals mean their conjunction: the same goal as in blocks_effects.sc.
goal on(d, a).
goal on(a, b) & on(b, c).
