sort button = {b1, b2}.
fluent pressed(button).
pressed(b1).

% The checker must report exactly (line:column: words of the message):
% expect 3:1: a fluent fact needs the situation s0
