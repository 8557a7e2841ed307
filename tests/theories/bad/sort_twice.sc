sort a = {x}.
sort a = {y}.

% The checker must report exactly (line:column: words of the message):
% expect 2:1: sort a is already declared at tests/theories/bad/sort_twice.sc:1:1
