sort none = 3..1.
sort ok = {a}.

% The checker must report exactly (line:column: words of the message):
% expect 1:13: sort none has no values
