fluent locked.
action push.
initially locked(do(push, s0)).

% The checker must report exactly (line:column: words of the message):
% expect 3:18: only the initial situation s0
