/* The kitchen's blocks and a [[label]] atom (world: tests/pick/kitchen_labels.toml): the robot
 * waves with its hand behind it, and block a goes to table_1. hand_in(back) is shared: the
 * world labels it, so reach and withdraw move the robot, and no grasp happens while the hand
 * is behind it. */
sort block = {a, b}.
sort pose = {a0, table_1, table_2, table_3, sink_1, stove_1}.
sort zone = {back}.
include "../../examples/kitchen/kitchen_domain.sc".
pose_on(a0, table).  pose_on(table_1, table).  pose_on(table_2, table).
pose_on(table_3, table).  pose_on(sink_1, sink).  pose_on(stove_1, stove).

shared hand_in(zone).
fluent waved(zone).
action reach(zone).
action withdraw(zone).
action wave(zone).
poss(reach(Z), S) <-> ~hand_in(Z, S).
poss(withdraw(Z), S) <-> hand_in(Z, S).
poss(wave(Z), S) <-> hand_in(Z, S).
reach(Z) causes hand_in(Z).
withdraw(Z) causes ~hand_in(Z).
wave(Z) causes waved(Z).

initially at(a, a0).
initially at(b, stove_1).
goal waved(back) & at(a, table_1) & ~hand_in(back).
