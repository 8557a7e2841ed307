sort thing = level + {a}.
sort level = 0..3.

% The checker must report exactly (line:column: words of the message):
% expect 1:14: sort level is used before it is declared (at tests/theories/bad/sort_before_decl.sc:2:1)
