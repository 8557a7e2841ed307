fluent locked.
fluent open.
action push.
push causes open if ~locked(S).

% The checker must report exactly (line:column: words of the message):
% expect 4:29: a situation term cannot appear in an effect axiom
