"""Validation by replay: an independent check of a decoded CPMP trajectory.

`validate(traj, theory, world)` replays the trajectory at fine resolution in pybullet and
checks it against the theory's semantics, without reading anything the planner computed
(no regions, no motion facts, no roadmap):

* the plan is executed with the plain-Python semantics (`sitcalc.progression.evaluate.execute`); the
  situations `s0 .. sn` give, per situation, the shared-fluent valuation (the ground shared
  atoms that are true, restricted to the atoms the world labels) and the movable-state
  obstacles present (each obstacle's `present_while` formula, checked against the theory and
  evaluated with `sitcalc.progression.evaluate.holds`);
* every consecutive waypoint pair is interpolated so that no joint moves more than
  `resolution` between checked states (`motion.checkers.collision.interpolate`), and every state is
  placed in pybullet (DIRECT mode, a private client): no link may meet a static obstacle, a
  present movable-state obstacle, or another link (self-collision); the hand (and the links
  below it) may touch only objects that a `hand_near` label refers to; any other link meeting
  an object is a collision; the joint limits must hold;
* the labels (the world's labeling functions at the hand point, which pybullet's forward
  kinematics places) must equal the valuation of the robot's current situation everywhere,
  except that each plan step whose action changes shared atoms changes the labels exactly
  once, directly from the valuation before to the valuation after, between two waypoints of
  that step; a step whose action changes no shared atom does not move the robot (it has no
  waypoints, or only copies of the current configuration).

Which situation the robot is in: the waypoints of step k (1-based) move the robot inside
`s(k-1)` to the start of the chosen transition and across it (motion/decoding/trajectory.py); the
label change is the moment the action happens, so states of step k from the change on are in
`s(k)`. Step 0 (the start) is in `s0`; moves tagged `len(plan) + 1` are in `s(n)`.

A timed trajectory (motion/decoding/timing.py) is checked in time too (`check_timing`): the
waypoint times start at 0 and never go back, the limits it was timed under are within the
world's (`motion.decoding.timing.limits_of`), no segment is faster than the world's limits allow,
and every sample lies on its segment, within the velocity and acceleration limits, with
velocities that integrate to its positions, and every waypoint is a sample at rest.

A failure raises `motion.errors.ValidationError` naming the plan step, the action, the
waypoint index and what went wrong; success returns a `ValidationReport`.
"""

from __future__ import annotations

import time

import numpy as np

from motion.checkers import make_checker
from motion.checkers.collision import interpolate
from motion.checkers.geometry import LabelFunctions
from motion.decoding.trajectory import Trajectory, Waypoint
from motion.errors import MotionError, ValidationError
from motion.roadmaps.roadmap import start_configuration
from motion.validation.replay import BOX_SLACK, PybulletReplay
from motion.validation.situations import obstacle_conditions, shared_atoms, situations, valuation
from motion.validation.timing_check import check_timing
from motion.world import World
from sitcalc.check.theory import Theory
from sitcalc.frozen import frozen

__all__ = ["BOX_SLACK", "PybulletReplay", "ValidationReport", "check_timing",
           "obstacle_conditions", "shared_atoms", "situations", "validate", "valuation"]

START_TOLERANCE = 1e-6  # radians: the first waypoint must be the world's start configuration
STILL_TOLERANCE = 1e-6  # radians: a step without shared effects must not move the robot


@frozen
class ValidationReport:
    """What a successful replay checked.

    `states`: configurations checked (waypoints and interpolated states); `segments`:
    consecutive waypoint pairs replayed; `label_changes`: label changes seen (one per plan step
    with shared effects); `transitions`: where they were, `(step, waypoint before, waypoint
    after)`; `steps`: plan length; `goal_reached`: the theory's goals hold after the plan;
    `seconds`: wall time of the replay."""

    states: int
    segments: int
    label_changes: int
    transitions: tuple[tuple[int, int, int], ...]
    steps: int
    goal_reached: bool
    seconds: float
    resolution: float
    backend: str
    duration: float | None = None  # seconds, when the trajectory is timed
    samples: int = 0  # samples checked, when it is timed


# --------------------------------------------------------------------------- validation


def _atoms(atoms: frozenset[str] | set[str]) -> str:
    return "{" + ", ".join(sorted(atoms)) + "}" if atoms else "{}"


def _difference(seen: frozenset[str], expected: frozenset[str]) -> str:
    parts = []
    extra = seen - expected
    missing = expected - seen
    if extra:
        parts.append(f"{', '.join(sorted(extra))} true but expected false")
    if missing:
        parts.append(f"{', '.join(sorted(missing))} false but expected true")
    return "; ".join(parts)


class _Validator:
    def __init__(
        self, traj: Trajectory, theory: Theory, world: World, resolution: float, backend: str
    ) -> None:
        self.traj = traj
        self.theory = theory
        self.world = world
        self.resolution = resolution
        self.backend = backend
        self.plan = tuple(traj.plan)
        self.n = len(self.plan)
        self.labels = LabelFunctions(world)
        shared = shared_atoms(theory)
        label_atoms = set(world.label_atoms)
        unlabeled = [a for a in shared if a not in label_atoms]
        if unlabeled:
            raise ValidationError(
                "the world gives no labeling function for the shared atom(s) "
                f"{', '.join(unlabeled)}, so the replay cannot check them"
            )
        self.compared = frozenset(shared)
        self.compared_index = [j for j, a in enumerate(world.label_atoms) if a in self.compared]
        self.touchable = frozenset(
            label.object for label in world.labels if label.kind == "hand_near"
        )
        self.sit = situations(theory, world, self.plan, self.compared)
        from motion.world.robot import Kinematics

        kin = Kinematics(world.robot)
        model = kin.model
        self.hand_link_names = frozenset(
            model.root if i < 0 else model.links[i] for i in kin.hand_links
        )
        self.states = 0
        self.segments = 0
        self.observed: list[tuple[int, int, int]] = []

    # ------------------------------------------------------------------ naming

    def where(self, step: int, index: int, detail: str = "") -> str:
        if 1 <= step <= self.n:
            head = f"plan step {step} ({self.plan[step - 1]})"
        elif step == 0:
            head = "the start (step 0)"
        else:
            head = f"after the plan (step {step})"
        return f"{head}, waypoint {index}{detail}"

    def fail(self, step: int, index: int, message: str, detail: str = "") -> None:
        raise ValidationError(f"{self.where(step, index, detail)}: {message}")

    # ------------------------------------------------------------------ structure

    def check_structure(self) -> None:
        traj = self.traj
        dof = self.world.robot.dof
        if not traj.waypoints:
            raise ValidationError("the trajectory has no waypoints")
        if len(traj.joint_names) != dof:
            raise ValidationError(
                f"the trajectory has {len(traj.joint_names)} joints, the world's robot {dof}"
            )
        previous = 0
        for index, w in enumerate(traj.waypoints):
            if len(w.q) != dof:
                self.fail(w.step, index, f"{len(w.q)} joint values, the robot has {dof}")
            if not all(np.isfinite(w.q)):
                self.fail(w.step, index, "a joint value is not finite")
            if w.step < previous:
                self.fail(w.step, index, f"steps go backwards (from {previous} to {w.step})")
            if w.step > self.n + 1:
                self.fail(w.step, index, f"step {w.step} is beyond the plan of {self.n} steps")
            expected = self.plan[w.step - 1] if 1 <= w.step <= self.n else None
            if w.action != expected:
                self.fail(
                    w.step, index, f"tagged with action {w.action!r}, the plan has {expected!r}"
                )
            previous = w.step
        first = traj.waypoints[0]
        if first.step != 0:
            self.fail(
                first.step, 0, "the trajectory must start with the start configuration (step 0)"
            )
        start = start_configuration(self.world)
        gap = float(np.max(np.abs(np.asarray(first.q) - start)))
        if gap > START_TOLERANCE:
            self.fail(
                0,
                0,
                f"the first waypoint is not the world's start configuration "
                f"{tuple(round(float(x), 6) for x in start)} (off by {gap:.3g} rad)",
            )

    # ------------------------------------------------------------------ replay

    def run(self) -> ValidationReport:
        began = time.perf_counter()
        self.check_structure()
        traj = self.traj
        sit = self.sit
        replay = PybulletReplay(self.world)
        screen = None if self.backend == "pybullet" else make_checker(self.world, self.backend)
        try:
            waypoints = traj.waypoints
            shared_steps = {
                k for k in range(1, self.n + 1) if sit.valuations[k - 1] != sit.valuations[k]
            }
            changed: set[int] = set()
            # the start
            self.check_states(
                replay,
                screen,
                np.asarray(waypoints[0].q)[None, :],
                0,
                0,
                None,
                changed,
                shared_steps,
            )
            for i in range(len(waypoints) - 1):
                a, b = waypoints[i], waypoints[i + 1]
                step = b.step
                if step > a.step:
                    self.finish_steps(a.step, step, changed, shared_steps, i)
                    self.check_still(replay, a, i, a.step, step - 1)
                qa, qb = np.asarray(a.q, dtype=float), np.asarray(b.q, dtype=float)
                states = interpolate(qa, qb, self.resolution)[1:]
                self.segments += 1
                self.check_states(replay, screen, states, step, i + 1, i, changed, shared_steps)
                if 1 <= step <= self.n and step not in shared_steps:
                    moved = float(np.max(np.abs(qb - qa)))
                    if moved > STILL_TOLERANCE:
                        self.fail(
                            step,
                            i + 1,
                            f"the action changes no shared fluent, so it must not move the "
                            f"robot, but it moves {moved:.3g} rad from waypoint {i}",
                        )
            self.finish_steps(
                waypoints[-1].step, self.n + 1, changed, shared_steps, len(waypoints) - 1
            )
            self.check_still(replay, waypoints[-1], len(waypoints) - 1, waypoints[-1].step, self.n)
        finally:
            replay.close()
            if screen is not None:
                screen.close()
        self.compare_transitions()
        self.compare_recorded_labels(replay)
        if traj.timing is not None:
            from motion.decoding.timing import limits_of

            check_timing(traj, limits_of(self.world))
        final = sit.states[-1]
        from sitcalc.progression.evaluate import goal_holds

        return ValidationReport(
            states=self.states,
            segments=self.segments,
            label_changes=len(self.observed),
            transitions=tuple(self.observed),
            steps=self.n,
            goal_reached=goal_holds(self.theory, final),
            seconds=time.perf_counter() - began,
            resolution=self.resolution,
            backend=self.backend,
            duration=None if traj.timing is None else traj.timing.duration,
            samples=0 if traj.timing is None else len(traj.timing.samples),
        )

    def finish_steps(
        self, done: int, upto: int, changed: set[int], shared_steps: set[int], index: int
    ) -> None:
        """Steps `done .. upto-1` are over: each one with shared effects must have changed the
        labels."""
        for k in range(max(done, 1), min(upto, self.n + 1)):
            if k in shared_steps and k not in changed:
                before, after = self.sit.valuations[k - 1], self.sit.valuations[k]
                has = self.traj.waypoints_of_step(k)
                what = (
                    f"the labels stay {_atoms(before)} up to waypoint {has[-1]}"
                    if has
                    else "the step has no waypoints"
                )
                raise ValidationError(
                    f"plan step {k} ({self.plan[k - 1]}): missing label change: the action "
                    f"changes the shared atoms from {_atoms(before)} to {_atoms(after)}, but "
                    f"{what}"
                )

    def check_states(
        self,
        replay: PybulletReplay,
        screen: object,
        states: np.ndarray,
        step: int,
        index: int,
        previous: int | None,
        changed: set[int],
        shared_steps: set[int],
    ) -> None:
        """Check the interpolated `states` of the segment ending at waypoint `index` (tagged
        `step`); `previous` is the segment's first waypoint (None for the start)."""
        count = len(states)
        hands = np.empty((count, 3))
        contacts: list[list[tuple[str, str, str, str | None]] | None] = [None] * count
        screened = None
        if screen is not None:
            screened = screen.contact_arrays(states)  # type: ignore[attr-defined]
        lower = np.asarray(self.world.robot.lower)
        upper = np.asarray(self.world.robot.upper)
        for j in range(count):
            replay.set(states[j])
            hands[j] = replay.hand_point()
            if screened is None or screened.static[j] or screened.movable[j]:
                contacts[j] = replay.meets()
        truth = self.labels.truth(hands)[:, self.compared_index]
        compared_atoms = [self.world.label_atoms[j] for j in self.compared_index]
        label_sets: dict[bytes, frozenset[str]] = {}
        for j in range(count):
            self.states += 1
            row = truth[j]
            key = row.tobytes()
            seen = label_sets.get(key)
            if seen is None:
                seen = frozenset(a for a, t in zip(compared_atoms, row.tolist(), strict=True) if t)
                label_sets[key] = seen
            detail = (
                f" (state {j + 1} of {count} between waypoints {previous} and {index})"
                if previous is not None
                else ""
            )
            situation = self.check_labels(seen, step, index, previous, changed, shared_steps,
                                          detail)
            # what the robot meets in that situation
            q = states[j]
            if np.any(q < lower - 1e-12) or np.any(q > upper + 1e-12):
                self.fail(step, index, "the configuration is outside the joint limits", detail)
            met = contacts[j]
            if met:
                self.check_contacts(met, step, index, situation, changed, shared_steps, detail)
            elif screened is not None and screened.static[j]:
                self.fail(
                    step,
                    index,
                    f"collision (backend {self.backend!r}; pybullet sees no contact)",
                    detail,
                )

    def check_labels(
        self,
        seen: frozenset[str],
        step: int,
        index: int,
        previous: int | None,
        changed: set[int],
        shared_steps: set[int],
        detail: str,
    ) -> int:
        """Which situation a state with labels `seen` of a segment tagged `step` is in (the
        step's label change recorded in `changed` when it happens here); a failure when
        `seen` fits neither side of it."""
        sit = self.sit
        situation = self.situation_of(step, changed, shared_steps)
        expected = sit.valuations[situation]
        if seen != expected:
            if step in shared_steps and step not in changed and seen == sit.valuations[step]:
                changed.add(step)
                assert previous is not None
                self.observed.append((step, previous, index))
                situation = step
            elif step in shared_steps and step in changed and seen == sit.valuations[step - 1]:
                self.fail(
                    step,
                    index,
                    "the labels change back to "
                    f"{_atoms(seen)}: a second label change in one step",
                    detail,
                )
            elif step in shared_steps:
                after = sit.valuations[step]
                target = after if step in changed else expected
                self.fail(
                    step,
                    index,
                    f"label mismatch: {_difference(seen, target)} (the action changes "
                    f"{_atoms(sit.valuations[step - 1])} to {_atoms(after)}; the labels "
                    f"here are {_atoms(seen)})",
                    detail,
                )
            else:
                why = (
                    "the start configuration's labels are not the valuation of s0"
                    if step == 0 and previous is None
                    else "label change where the plan has none"
                )
                self.fail(step, index, f"{why}: {_difference(seen, expected)}", detail)
        return situation

    def situation_of(self, step: int, changed: set[int], shared_steps: set[int]) -> int:
        """The situation of a state of a segment tagged `step`: before the step's label
        change `s(step-1)`, after it `s(step)`. (A step without shared effects may only repeat
        the configuration; `check_still` checks it in `s(step)` too.)"""
        if step == 0:
            return 0
        if step > self.n:
            return self.n
        if step in shared_steps and step in changed:
            return step
        return step - 1

    def check_still(
        self, replay: PybulletReplay, waypoint: Waypoint, index: int, first: int, last: int
    ) -> None:
        """The robot stands at `waypoint` while the actions of steps `first+1 .. last` (none of
        which moves it) happen: it must be free in situations `s(first) .. s(last)`."""
        first = max(first, 0)
        last = min(last, self.n)
        if last < first:
            return
        q = np.asarray(waypoint.q, dtype=float)
        replay.set(q)
        met = replay.meets()
        for situation in range(first, last + 1):
            present = self.sit.present[situation]
            for link, kind, name, condition in met:
                if kind == "movable" and name in present:
                    label = (
                        f"plan step {situation} ({self.plan[situation - 1]})"
                        if situation
                        else "the start"
                    )
                    raise ValidationError(
                        f"{label}, waypoint {index}: collision: the robot stands still while "
                        f"the obstacle {name!r} is present in situation s{situation} (present "
                        f"while {condition}); {link} meets it"
                    )

    def check_contacts(
        self,
        met: list[tuple[str, str, str, str | None]],
        step: int,
        index: int,
        situation: int,
        changed: set[int],
        shared_steps: set[int],
        detail: str,
    ) -> None:
        present = self.sit.present[situation]
        for link, kind, name, condition in met:
            if kind == "static":
                self.fail(step, index, f"collision: {link} meets the obstacle {name!r}", detail)
            if kind == "self":
                self.fail(step, index, f"self-collision: {link} meets {name}", detail)
            if kind == "object":
                if link not in self.hand_link_names:
                    self.fail(
                        step,
                        index,
                        f"collision: {link} (not the hand) touches the object {name!r}",
                        detail,
                    )
                if name not in self.touchable:
                    self.fail(
                        step,
                        index,
                        f"collision: the hand touches the object {name!r}, which no "
                        "label refers to",
                        detail,
                    )
            if kind == "movable" and name in present:
                self.fail(
                    step,
                    index,
                    f"collision: {link} meets the obstacle {name!r}, present in situation "
                    f"s{situation} (present while {condition})",
                    detail,
                )

    def compare_transitions(self) -> None:
        declared = sorted(self.traj.transitions)
        observed = sorted(self.observed)
        if declared != observed:
            raise ValidationError(
                f"the trajectory's transitions {declared} are not where the replay sees the "
                f"labels change: {observed}"
            )

    def compare_recorded_labels(self, replay: PybulletReplay) -> None:
        """When the trajectory records labels per waypoint, they must be the replay's."""
        recorded = self.traj.labels
        if not recorded:
            return
        if len(recorded) != len(self.traj.waypoints):
            raise ValidationError(
                f"the trajectory records labels for {len(recorded)} of its "
                f"{len(self.traj.waypoints)} waypoints"
            )
        from motion.world.robot import Kinematics

        kin = Kinematics(self.world.robot)
        qs = np.array([w.q for w in self.traj.waypoints], dtype=float)
        truth = self.labels.truth(kin.hand_points(qs))
        for index, (row, rec) in enumerate(zip(truth, recorded, strict=True)):
            seen = frozenset(a for a, t in zip(self.world.labels, row.tolist(), strict=True) if t)
            atoms = frozenset(la.atom for la in seen) & self.compared
            if atoms != frozenset(rec) & self.compared:
                w = self.traj.waypoints[index]
                self.fail(
                    w.step,
                    index,
                    f"the recorded labels {_atoms(set(rec))} are not the replay's {_atoms(atoms)}",
                )


def validate(
    traj: Trajectory,
    theory: Theory,
    world: World,
    *,
    resolution: float = 0.01,
    backend: str = "pybullet",
) -> ValidationReport:
    """Replay `traj` and check it against `theory` in `world` (see the module docstring).

    `backend` "pybullet" checks every state in pybullet; "fast" or "fcl" screen the states
    with that backend and ask pybullet only about the states it finds in contact (faster,
    less independent of the planner). Raises `ValidationError` on the first violation."""
    if not resolution > 0:
        raise ValidationError(f"the replay resolution must be positive, not {resolution}")
    if backend not in ("pybullet", "fast", "fcl"):
        raise MotionError(f"unknown collision backend {backend!r} (pybullet, fast or fcl)")
    return _Validator(traj, theory, world, resolution, backend).run()
