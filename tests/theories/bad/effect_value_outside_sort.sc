fluent floor : 0..3.
action jump.
initially floor = 0.
jump causes floor = 7.

% The checker must report exactly (line:column: words of the message):
% expect 4:21: 7 is not in 0..3
