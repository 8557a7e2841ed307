sort button = {b1, b2}.
fluent pressed(button).
action push(button).
push(B) causes presed(B).

% The checker must report exactly (line:column: words of the message):
% expect 4:16: unknown symbol presed; did you mean pressed?
