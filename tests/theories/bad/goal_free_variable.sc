sort button = {b1, b2}.
fluent pressed(button).
goal pressed(B).

% The checker must report exactly (line:column: words of the message):
% expect 3:14: goal has a free variable B; quantify it
