sort button = {b1, b2}.
fluent pressed(button).
initially ~pressed(B).
pressed(b2, s0).

% The checker must report exactly (line:column: words of the message):
% expect 4:1: contradictory initial literals: pressed(b2) here and ~pressed(b2) at tests/theories/bad/initially_contradiction.sc:3:11
