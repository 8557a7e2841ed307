/* A Franka Panda at a control panel (world.toml): six buttons; a door in front of the start
 * button, closed at first. The door is geometry only (present while ~door_open): logic
 * alone does not know that it blocks the start button.
 *
 * Logic alone (cpmp solve panda.sc): push(start) push(red) push(green) in some order.
 * With motion (cpmp plan panda.sc world.toml): the open button comes before start, and a
 * button is released before the next one is pushed when the hand cannot touch both.
 */

sort button = {red, green, blue, open, stop, start}.

shared touching(button).                 % labeled by the world from the hand's position
fluent pushed(button).
fluent door_open.

action push(button).
action release(button).

poss(release(B), S) <-> touching(B, S).

push(B) causes touching(B).
push(B) causes pushed(B).
push(open) causes door_open.
release(B) causes ~touching(B).

goal pushed(red) & pushed(green) & pushed(start).
