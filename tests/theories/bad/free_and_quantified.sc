sort button = {b1, b2}.
fluent pressed(button).
always (exists B. pressed(B)) | ~pressed(B).

% The checker must report exactly (line:column: words of the message):
% expect 3:42: B is used both free and quantified
