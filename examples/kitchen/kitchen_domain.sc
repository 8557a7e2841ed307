/* The kitchen's actions (included by kitchen.sc and kitchen_three.sc, which declare the
 * sorts `block` and `pose` and give the facts of `pose_on`): after PDDLStream's kuka example, a block
 * is cooked on the stove once it has been cleaned in the sink.
 *
 * at(B, P) and holding(B) are shared: the world labels them (examples/kitchen/world.toml),
 * and the robot realizes pick and place by grasping and releasing the block at pose P.
 * clean and cook do not move the robot.
 */

sort surface = {table, sink, stove}.
rigid pose_on(pose, surface).           % the world's pose P is on surface S

shared at(block, pose).                  % block B rests at pose P
shared holding(block).                   % the hand holds block B
fluent cleaned(block).
fluent cooked(block).

action pick(block, pose).
action place(block, pose).
action clean(block).
action cook(block).

poss(pick(B, P), S) <-> at(B, P, S) & ~exists C: block. holding(C, S).
poss(place(B, P), S) <-> holding(B, S) & ~exists C: block. at(C, P, S).
poss(clean(B), S) <-> exists P: pose. at(B, P, S) & pose_on(P, sink).
poss(cook(B), S) <-> cleaned(B, S) & exists P: pose. at(B, P, S) & pose_on(P, stove).

pick(B, P) causes holding(B).
pick(B, P) causes ~at(B, P).
place(B, P) causes at(B, P).
place(B, P) causes ~holding(B).
clean(B) causes cleaned(B).
cook(B) causes cooked(B).
