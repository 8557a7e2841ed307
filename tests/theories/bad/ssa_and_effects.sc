fluent locked.
action lock.
action unlock.
locked(do(A, S)) <-> A = lock | locked(S) & A != unlock.
unlock causes ~locked.

% The checker must report exactly (line:column: words of the message):
% expect 5:15: fluent locked has a successor state axiom (at tests/theories/bad/ssa_and_effects.sc:4:1)
