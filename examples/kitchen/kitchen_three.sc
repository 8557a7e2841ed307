/* Three blocks rearranged in the kitchen (issue 29; world: examples/kitchen/world_three.toml):
 * a stands on the table at a0, b on the stove, c in the sink. The goal puts a on the stove,
 * b in the sink and c where a stood: a cycle, so one block must wait somewhere else first.
 *
 *   cpmp plan examples/kitchen/kitchen_three.sc examples/kitchen/world_three.toml
 *
 * The fewest actions (8), e.g.: pick(c,sink_1) place(c,P) pick(b,stove_1) place(b,sink_1)
 * pick(a,a0) place(a,stove_1) pick(c,P) place(c,a0), with P a free table pose.
 */

sort block = {a, b, c}.
sort pose = {a0, table_1, table_2, table_3, sink_1, stove_1}.   % the world's poses

include "kitchen_domain.sc".

pose_on(a0, table).  pose_on(table_1, table).  pose_on(table_2, table).
pose_on(table_3, table).  pose_on(sink_1, sink).  pose_on(stove_1, stove).

initially at(a, a0).
initially at(b, stove_1).
initially at(c, sink_1).

goal at(a, stove_1) & at(b, sink_1) & at(c, a0).
