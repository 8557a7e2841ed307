/* The paper's phone ("An Experiment in Simulation"): a robot arm calls three numbers on a
 * wall with 8 buttons.
 *
 *   key1 (P1), key2 (P2), unlock (P3), lock (P4)   lock and unlock the phone
 *   num_a (#A, P5), num_b (#B, P6), num_c (#C, P7)  select a number
 *   call (P8)                                       call the selected number
 *
 * Initially the phone is locked. Pushing unlock after both keys are pressed unlocks it.
 * While it is unlocked a number can be selected and then called with the call button.
 *
 * Our reading of "After a call, the buttons are automatically unlocked": the number and
 * call buttons stay usable after a call (the phone does not lock itself again), while the
 * two key buttons pop back out and the selection is cleared. So one unlock serves all
 * three calls, and locking the phone again would need both keys pressed anew before the
 * next unlock.
 *
 * Motion: push(B) needs the hand at button B. This file is the logic only; the world
 * description of the motion layer supplies where the buttons are and when the hand touches
 * one. No fluent here is shared.
 *
 * shortest plan: 9 actions, e.g.
 *   push(key1) push(key2) push(unlock) push(num_a) push(call)
 *   push(num_b) push(call) push(num_c) push(call)
 */

sort button = {key1, key2, unlock, lock, num_a, num_b, num_c, call}.
sort key    = {key1, key2}.              % constants may belong to several sorts
sort number = {num_a, num_b, num_c}.

fluent locked.                           % the number and call buttons do not move
fluent pressed(key).                     % a key button is latched in
fluent selected : number + {none}.       % the number the next call goes to
fluent called(number).                   % that number has been called

action push(button).

% ---------------------------------------------------------------- preconditions
% Key, unlock and lock buttons can always be pushed; the others only while unlocked.
poss(push(B), S) <-> ~locked(S) | B in {key1, key2, unlock, lock}.

% ---------------------------------------------------------------- effects
% K fills both push's argument (a button) and pressed's (a key): it ranges over the keys.
push(K) causes pressed(K).
push(unlock) causes ~locked if pressed(key1) & pressed(key2).
push(lock) causes locked & selected = none.

% N ranges over button and number + {none}: the three number buttons.
push(N) causes selected = N.

% A call goes to the selected number; afterwards the keys pop out and nothing is selected.
push(call) causes called(N) if selected = N.
push(call) causes selected = none & ~pressed(K) if selected != none.

% ---------------------------------------------------------------- state constraints
% A number is selected only while the phone is unlocked.
always locked -> selected = none.

% ---------------------------------------------------------------- initial situation
initially locked & selected = none.
~pressed(key1, s0).                      % redundant (closed world), shown for the syntax
~pressed(key2, s0).

% ---------------------------------------------------------------- goal
goal forall N: number. called(N).
