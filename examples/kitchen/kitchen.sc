/* Pick and place in a kitchen (issue 29; world: examples/kitchen/world.toml): block a must be
 * cooked, which needs it cleaned in the sink first and then put on the stove, where block b
 * stands in the way.
 *
 *   cpmp plan examples/kitchen/kitchen.sc examples/kitchen/world.toml --render kitchen.gif
 *
 * The fewest actions (8): pick(b,stove_1) place(b,P) pick(a,a0) place(a,sink_1) clean(a)
 * pick(a,sink_1) place(a,stove_1) cook(a), with P a table pose the robot can reach.
 */

sort block = {a, b}.
sort pose = {a0, table_1, table_2, table_3, sink_1, stove_1}.   % the world's poses

include "kitchen_domain.sc".

pose_on(a0, table).  pose_on(table_1, table).  pose_on(table_2, table).
pose_on(table_3, table).  pose_on(sink_1, sink).  pose_on(stove_1, stove).

initially at(a, a0).
initially at(b, stove_1).

goal cooked(a).
