/* The phone of phone.sc with motion: the hand must touch a button to push it.
 *
 * touching(B) is shared: the world (world.toml, world_j2..j9.toml) labels it from the
 * configuration (the hand within 2 cm of button B's face). A push is realized by a
 * roadmap transition into contact with the button. The hand leaves contact only by an
 * action, release(B): a label change that no action explains is not a move.
 *
 * Logic alone (cpmp solve phone_motion.sc): 9 actions, the plan of phone.sc. Logically the
 * hand may touch several buttons at once, so no release is needed, e.g.
 *   push(key1) push(key2) push(unlock) push(num_a) push(call)
 *   push(num_c) push(call) push(num_b) push(call)
 *
 * With motion (cpmp plan phone_motion.sc world.toml): 17 actions, measured on the 5-joint
 * world with 3000 and 80000 roadmap vertices. The buttons are 14 cm apart, so the hand never
 * touches two at once: a push of another button needs the old one released first (the
 * transition must switch on exactly touching(B)). The 9 pushes and 8 releases, e.g.
 *   push(key2) release(key2) push(key1) release(key1) push(unlock) release(unlock)
 *   push(num_b) release(num_b) push(call) release(call) push(num_a) release(num_a)
 *   push(call) release(call) push(num_c) release(num_c) push(call)
 */

include "phone.sc".

shared touching(button).

action release(button).

poss(release(B), S) <-> touching(B, S).

push(B) causes touching(B).
release(B) causes ~touching(B).
