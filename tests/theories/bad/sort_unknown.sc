sort button = {a, b}.
fluent pressed(buton).

% The checker must report exactly (line:column: words of the message):
% expect 2:16: unknown sort buton; did you mean button?
