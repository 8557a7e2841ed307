sort button = {b1, b2}.
fluent pressed(button).
action pressed(button).

% The checker must report exactly (line:column: words of the message):
% expect 3:1: pressed is already declared at tests/theories/bad/symbol_twice.sc:2:1
