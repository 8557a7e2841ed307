fluent shower_on.
fluent door_open.
initially shower_on & door_open.
always ~(shower_on & door_open).

% The checker must report exactly (line:column: words of the message):
% expect 4:1: state constraint is false in the initial situation
