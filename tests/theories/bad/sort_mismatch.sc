sort button = {b1, b2}.
sort room = {kitchen, hall}.
fluent pressed(button).
action push(button).
push(kitchen) causes pressed(b1).

% The checker must report exactly (line:column: words of the message):
% expect 5:6: sort mismatch: kitchen is not in button
