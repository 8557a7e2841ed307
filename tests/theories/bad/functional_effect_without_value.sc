fluent floor : 0..3.
action up.
initially floor = 0.
up causes ~floor.

% The checker must report exactly (line:column: words of the message):
% expect 4:12: floor is a functional fluent: an effect gives it a value
