sort button = {b1, b2}.
fluent pressed(button).
goal pressed(b1, b2).

% The checker must report exactly (line:column: words of the message):
% expect 3:6: fluent pressed takes 1 argument (button), but is given 2
