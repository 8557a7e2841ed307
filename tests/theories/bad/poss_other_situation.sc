fluent locked.
action unlock.
poss(unlock, S) <-> locked(S1).

% The checker must report exactly (line:column: words of the message):
% expect 3:28: may only mention the situation S, not the situation S1
