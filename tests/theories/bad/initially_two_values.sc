fluent floor : 0..3.
initially floor = 1.
floor(s0) = 2.

% The checker must report exactly (line:column: words of the message):
% expect 3:1: floor is given two initial values: 1
