fluent locked.
action push.
poss(push, S) <-> locked(S).
poss(push, S) <-> ~locked.

% The checker must report exactly (line:column: words of the message):
% expect 4:1: action push already has a precondition axiom (at tests/theories/bad/poss_twice.sc:3:1)
