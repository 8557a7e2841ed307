sort room = {r1, r2}.
rigid adjacent(room, room).
initially adjacent(r1, r2).

% The checker must report exactly (line:column: words of the message):
% expect 3:11: adjacent is a rigid: state it as a fact
