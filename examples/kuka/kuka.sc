/* A KUKA iiwa at a wall of six buttons (world.toml). Pushing a button lights it; button b5
 * opens the guard in front of b6. The guard is geometry only: logic alone does not know it.
 *
 * Logic alone (cpmp solve kuka.sc): push(b1) push(b6).
 * With motion (cpmp plan kuka.sc world.toml): the guard (present while ~guard_open) blocks
 * every way to b6, so the plan pushes b5 first and releases each button before the next
 * (the buttons are 25 cm apart: the hand touches one at a time).
 */

sort button = {b1, b2, b3, b4, b5, b6}.

shared touching(button).                 % labeled by the world from the hand's position
fluent lit(button).
fluent guard_open.

action push(button).
action release(button).

poss(release(B), S) <-> touching(B, S).

push(B) causes touching(B).
push(B) causes lit(B).
push(b5) causes guard_open.
release(B) causes ~touching(B).

goal lit(b1) & lit(b6).
