"""`cpmp view TRAJ.json`: a trajectory in 3D, in the browser.

The viewer is viser (a Python web server with a three.js client shipped in its wheel): the
robot (its URDF's collision geometry, or the generated arm's capsules and hand), the static
obstacles, the movable ones (shown only in the situations where their `present_while` holds),
the buttons and switches (lit while a label that refers to them holds) with their names, the
`hand_in` regions, the movable objects of a pick-and-place world (resting where the theory's
`at(O,P)` puts them, or in the hand by the grasp the trajectory records), and a panel with
the caption of the current frame (plan step, action, time, the shared fluents that hold), a
timeline slider over the frames, a step slider over the plan's steps, and a play switch.

Two parts: `ViewModel` is plain data (the frames, with their configuration, step and
situation; captions; which obstacles are present and which objects are lit), computed from
the trajectory, the world and the theory with the semantics the validator replays
(`motion.validation.validate.situations`); `serve` shows a model with viser.

    cpmp view TRAJ.json [--world WORLD.toml] [--theory THEORY.sc] [--host H] [--port N]
              [--step K] [--seconds S] [--open]

The theory and the world are the ones the trajectory names (as written, else next to the
file), unless given. Registered through the entry-point group `cpmp.commands`
(`view = "motion.view:register"`).

The package: `model` (`ViewModel`, plain data, numpy), `viewer` (`Viewer`, viser), `command`
(the options and `run_view`; it imports the other two only when run, so `cpmp --help` does
not load them).
"""

from motion.view.command import register, run_view

__all__ = ["register", "run_view"]
