sort button = {b1, b2}.
action push(button).
poss(push(b1), S) <-> true.

% The checker must report exactly (line:column: words of the message):
% expect 3:11: must be distinct variables
