fluent locked.
fluent open.
always ~(open(s0) & locked).

% The checker must report exactly (line:column: words of the message):
% expect 3:15: a situation term cannot appear in a state constraint
