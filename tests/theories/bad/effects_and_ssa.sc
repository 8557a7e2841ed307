fluent locked.
action lock.
lock causes locked.
locked(do(A, S)) <-> A = lock | locked(S).

% The checker must report exactly (line:column: words of the message):
% expect 4:1: fluent locked has effect axioms (at tests/theories/bad/effects_and_ssa.sc:3:13)
