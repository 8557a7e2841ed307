/* Blocks world with effect axioms (the compiler derives the successor state axioms by
 * explanation closure). blocks_ssa.sc is the same transition system written with successor
 * state axioms; both describe this instance:
 *
 *      d
 *      c                     d
 *      a   b        ==>      a
 *   -----------              b
 *                            c
 *                         -------
 *
 * shortest plan: 5 actions
 *   move(d,table) move(c,table) move(b,c) move(a,b) move(d,a)
 */

include "blocks_decls.sc".

% X must be clear, and so must Y unless it is the table; no block onto itself, no move that
% leaves everything where it is. The parentheses keep each quantifier's scope short (a
% quantifier reaches as far right as possible).
poss(move(X, Y), S) <->
    X != Y & ~on(X, Y, S) &
    ~(exists Z: block. on(Z, X, S)) &
    (Y = table | ~(exists Z: block. on(Z, Y, S))).

move(X, Y) causes on(X, Y).
move(X, Y) causes ~on(X, Z) if Z != Y.  % Z: every place X leaves

initially on(c, a) & on(d, c) & on(a, table) & on(b, table).

goal on(d, a) & on(a, b) & on(b, c).
