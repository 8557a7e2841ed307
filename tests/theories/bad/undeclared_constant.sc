sort button = {b1, b2}.
fluent pressed(button).
goal exists B: button. pressed(B) & B != b3.

% The checker must report exactly (line:column: words of the message):
% expect 3:42: unknown symbol b3
