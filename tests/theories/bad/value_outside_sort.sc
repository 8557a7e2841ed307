fluent floor : 0..3.
initially floor = 0.
goal floor = 7.

% The checker must report exactly (line:column: words of the message):
% expect 3:14: sort mismatch: 7 is not in 0..3, the sort of the value of floor
