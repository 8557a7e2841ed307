action wait.
fluent done.
goal exists A. A = wait.

% The checker must report exactly (line:column: words of the message):
% expect 3:16: action variables can only appear in successor state axioms
