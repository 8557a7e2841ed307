% Blocks world: the sorts, fluent and action shared by blocks_effects.sc and blocks_ssa.sc.
% (A theory on its own: declarations only, nothing happens and there is no goal.)

sort block = {a, b, c, d}.
sort place = block + {table}.            % a block sits on another block or on the table

fluent on(block, place).                 % on(X, Y): block X sits directly on Y
action move(block, place).               % move(X, Y): put block X onto Y

% clear(X) is not a fluent: "nothing is on X" is written out where it is needed.
