fluent locked.
goal locked(s0).

% The checker must report exactly (line:column: words of the message):
% expect 2:13: a situation term cannot appear in goal
