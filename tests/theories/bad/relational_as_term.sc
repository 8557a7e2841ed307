sort button = {b1, b2}.
fluent pressed(button).
fluent held : button.
initially held = b1.
goal held = pressed(b1).

% The checker must report exactly (line:column: words of the message):
% expect 5:13: fluent pressed is true or false; it cannot be used as a value
