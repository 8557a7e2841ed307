fluent n : 0..3.
initially n = 0.
goal exists X. X + 1 = 2.

% The checker must report exactly (line:column: words of the message):
% expect 3:13: cannot infer the sort of X
