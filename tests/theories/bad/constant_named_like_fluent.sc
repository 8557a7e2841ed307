fluent lock.
sort button = {key1, lock}.

% The checker must report exactly (line:column: words of the message):
% expect 2:22: constant lock has the name of the fluent
