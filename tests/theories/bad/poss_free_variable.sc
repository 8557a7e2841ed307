sort block = {a, b}.
fluent on(block, block).
action pickup(block).
poss(pickup(X), S) <-> ~on(Y, X).

% The checker must report exactly (line:column: words of the message):
% expect 4:28: variable Y in the precondition axiom of pickup is not an argument of pickup
