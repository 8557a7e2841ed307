sort room = {kitchen, hall}.
sort button = {b1, b2}.
fluent in_room(room).
fluent pressed(button).
always pressed(X) -> in_room(X).

% The checker must report exactly (line:column: words of the message):
% expect 5:16: X has no possible value: button (argument 1 of pressed) and room (argument 1 of in_room)
