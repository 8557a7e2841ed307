/* The kitchen's blocks with an action that moves a block without the hand: no transition of
 * the layered roadmap realizes it, so the only plans pick and place. */
sort block = {a, b}.
sort pose = {a0, table_1, table_2, table_3, sink_1, stove_1}.
include "../../examples/kitchen/kitchen_domain.sc".
pose_on(a0, table).  pose_on(table_1, table).  pose_on(table_2, table).
pose_on(table_3, table).  pose_on(sink_1, sink).  pose_on(stove_1, stove).
action teleport(block, pose, pose).
poss(teleport(B, P, Q), S) <-> at(B, P, S) & P != Q & ~exists C: block. at(C, Q, S).
teleport(B, P, Q) causes at(B, Q).
teleport(B, P, Q) causes ~at(B, P).
initially at(a, a0).
initially at(b, stove_1).
goal at(a, table_2).
