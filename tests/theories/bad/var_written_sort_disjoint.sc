sort room = {kitchen, hall}.
sort button = {b1, b2}.
fluent pressed(button).
goal exists X: room. pressed(X).

% The checker must report exactly (line:column: words of the message):
% expect 4:13: X has no possible value: room (its quantifier) and button
