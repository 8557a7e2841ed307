sort a = {x} + a.

% The checker must report exactly (line:column: words of the message):
% expect 1:16: sort a is defined in terms of itself
