sort room = {r1, r2}.
rigid adjacent(room, room).
adjacent(X, r1).

% The checker must report exactly (line:column: words of the message):
% expect 3:10: a rigid fact must be ground
