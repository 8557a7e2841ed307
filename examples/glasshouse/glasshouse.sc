/* The paper's motivating example ("A Motivating Example", figures 1 and 2): a robot arm
 * takes care of beans in a glasshouse. Beans need water and light. The arm stands in the
 * main room; the light switch is in the bean room, the shower switch in the small room.
 *
 *        +-------------+      d2      +-------------+
 *        |    small    |=====door=====|    bean     |
 *        | shower sw.  |              | light sw.   |
 *        +------ ------+              +------ ------+
 *          (opening)                     d1 (door)
 *        +------ ---------------------------- ------+
 *        |                 main (arm)               |
 *        +------------------------------------------+
 *
 * At any time either the shower is off or the doors are closed, or both (the water must
 * not run out of the bean room). The shower waters the beans while it runs and must be
 * off again at the end.
 *
 * There are two ways to reach the light: through the small room and door d2, or through
 * door d1 straight from the main room. Logically the first is shorter:
 *
 *   shortest plan (logic only): 6 actions
 *     go(small) switch_on(shower) switch_off(shower) open(d2) go(bean) switch_on(light)
 *
 * but the arm is not long enough to reach the light switch that way (the paper's missing
 * downward solution): with motion (cpmp plan glasshouse.sc world.toml) that plan is refused
 * at go(bean), since no roadmap transition leads from the small room into the bean room.
 * The plan with motion goes through d1 (7 actions, measured with 5000 roadmap vertices):
 *     go(small) switch_on(shower) switch_off(shower) go(main) open(d1) go(bean)
 *     switch_on(light)
 *
 * Motion: the room the hand is in is the shared fluent `hand_in`, labelled by the world
 * description from the hand's position; the doors are obstacles of the world while they
 * are closed.
 */

sort room   = {main, small, bean}.
sort door   = {d1, d2}.
sort switch = {light, shower}.

rigid door_between(door, room, room).    % door D joins the two rooms (both orders)
door_between(d1, main, bean).   door_between(d1, bean, main).
door_between(d2, small, bean).  door_between(d2, bean, small).

rigid opening(room, room).               % a passage without a door
opening(main, small).  opening(small, main).

rigid switch_in(switch, room).
switch_in(light, bean).  switch_in(shower, small).

shared hand_in(room).                    % the hand is in this room (fixed by the arm)
fluent door_open(door).
fluent on(switch).
fluent watered.                          % the beans have had their water

action go(room).                         % move the hand into a neighbouring room
action open(door).
action close(door).
action switch_on(switch).
action switch_off(switch).

% ---------------------------------------------------------------- preconditions
poss(go(R), S) <->
    ~hand_in(R, S) &
    exists Q: room. hand_in(Q, S) &
        (opening(Q, R) | exists D: door. door_between(D, Q, R) & door_open(D, S)).

% a door is worked from either of the rooms it joins
poss(open(D), S)  <-> ~door_open(D, S) & exists R, Q: room. hand_in(R, S) & door_between(D, R, Q).
poss(close(D), S) <-> door_open(D, S) & exists R, Q: room. hand_in(R, S) & door_between(D, R, Q).

poss(switch_on(W), S)  <-> ~on(W, S) & exists R: room. hand_in(R, S) & switch_in(W, R).
poss(switch_off(W), S) <-> on(W, S) & exists R: room. hand_in(R, S) & switch_in(W, R).

% ---------------------------------------------------------------- effects
go(R) causes hand_in(R).
go(R) causes ~hand_in(Q) if Q != R.
open(D) causes door_open(D).
close(D) causes ~door_open(D).
switch_on(W) causes on(W).
switch_on(shower) causes watered.
switch_off(W) causes ~on(W).

% ---------------------------------------------------------------- state constraints
% At any time either the shower is off or the doors are closed (D: every door).
always ~(on(shower) & door_open(D)).

% ---------------------------------------------------------------- initial situation
initially hand_in(main).                 % everything else is false: doors closed, all off

% ---------------------------------------------------------------- goal
goal watered & on(light) & ~on(shower).
