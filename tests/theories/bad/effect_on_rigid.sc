sort room = {r1, r2}.
rigid adjacent(room, room).
action build.
build causes adjacent(r1, r2).

% The checker must report exactly (line:column: words of the message):
% expect 4:14: adjacent is a rigid
