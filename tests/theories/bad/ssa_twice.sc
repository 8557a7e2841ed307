fluent locked.
action lock.
locked(do(A, S)) <-> A = lock.
locked(do(A, S)) <-> A = lock | locked(S).

% The checker must report exactly (line:column: words of the message):
% expect 4:1: fluent locked already has a successor state axiom (at tests/theories/bad/ssa_twice.sc:3:1)
