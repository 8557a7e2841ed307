sort button = {b1, b2}.
action push(button).
push(B) causes pressed(B).
fluent pressed(button).
initially ~pressed(b1).

% The checker must report exactly (line:column: words of the message):
% expect 3:16: fluent pressed is used before it is declared (at tests/theories/bad/symbol_before_decl.sc:4:1)
