sort thing = {a, b} + 0..2.
fluent holder : thing.
action bump.
initially holder = 0.
bump causes holder = C + 1 if holder = C.

% The checker must report exactly (line:column: words of the message):
% expect 5:22: C is used as an integer
