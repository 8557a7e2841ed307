fluent locked.
fluent open.
initially locked | open.

% The checker must report exactly (line:column: words of the message):
% expect 3:11: initially takes a conjunction of fluent literals
