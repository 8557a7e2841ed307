sort button = {b1, b2}.
fluent pressed(button).
goal exists X. X = b1.

% The checker must report exactly (line:column: words of the message):
% expect 3:13: cannot infer the sort of X
