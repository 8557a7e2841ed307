fluent floor : 0..3.
initially floor = 0.
goal floor.

% The checker must report exactly (line:column: words of the message):
% expect 3:6: floor is a functional fluent
