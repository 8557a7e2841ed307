sort button = {b1, b2}.
fluent pressed(button).
action push(button).
pressed(b1, do(A, S)) <-> A = push(b1).

% The checker must report exactly (line:column: words of the message):
% expect 4:9: must be distinct variables
