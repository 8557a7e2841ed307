"""`ViewModel`: what the viewer shows, frame by frame, as plain data (the package docstring)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

import sitcalc
from motion.decoding.trajectory import read_trajectory
from motion.pickplace.world import has_movables, load_pick_world
from motion.validation.validate import shared_atoms, situations
from motion.world import load_world
from motion.world.robot import Kinematics, transform
from sitcalc.errors import CpmpError
from sitcalc.frozen import frozen

FRAME_SECONDS = 0.05  # a timed trajectory: one frame every 50 ms of its time
FRAME_RADIANS = 0.05  # an untimed one: one frame every 0.05 rad of the largest joint move
MAX_FRAMES = 4000  # frames are spread more thinly beyond this


@frozen
class Frame:
    """One moment of the trajectory: the configuration `q`, the plan step being done (0: the
    start), the situation the world is in, the time (None: untimed), and `waypoint` when the
    frame is exactly at one (else the segment's end waypoint is `segment`)."""

    q: tuple[float, ...]
    step: int
    situation: int
    t: float | None
    segment: int
    waypoint: int | None



def _resolve(path: str, traj_file: Path, what: str, option: str) -> Path:
    """A file the trajectory names: as written (relative to the working directory), else
    next to the trajectory file."""
    if not path:
        raise CpmpError(f"{traj_file}: the trajectory names no {what}; give {option}")
    candidates = [Path(path), traj_file.parent / path, traj_file.parent / Path(path).name]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise CpmpError(
        f"{traj_file}: the {what} it names, {path!r}, is not found (relative to the "
        f"working directory or to the trajectory); give {option}"
    )


class ViewModel:
    """What the viewer shows, frame by frame (the module docstring)."""

    def __init__(self, traj: Any, world: Any, theory: Any, pick: Any = None) -> None:
        self.traj = traj
        self.world = world
        self.theory = theory
        self.pick = pick  # motion.pickplace.world.PickWorld, or None
        if not traj.waypoints:
            raise CpmpError("the trajectory has no waypoints")
        if len(traj.waypoints[0].q) != world.robot.dof:
            raise CpmpError(
                f"the trajectory has {len(traj.waypoints[0].q)} joints, the world's "
                f"robot {world.robot.dof}"
            )
        atoms = frozenset(world.label_atoms) | frozenset(pick.atoms() if pick else ())
        labeled = frozenset(shared_atoms(theory)) & atoms
        self.sit = situations(theory, world, traj.plan, labeled)
        self.n = len(traj.plan)
        self.frames = tuple(self._frames())
        self.first_frame = self._first_frames()
        self._kin: Any = None
        if pick is not None:
            self._check_held()

    # ------------------------------------------------------------------ frames

    def _frames(self) -> list[Frame]:
        traj = self.traj
        q = np.array([w.q for w in traj.waypoints], dtype=float)
        times = traj.times
        sits = traj.situations()
        arcs = {(i, j) for _s, i, j in traj.transitions}
        counts = []
        for i in range(len(q) - 1):
            if times:
                span = times[i + 1] - times[i]
                counts.append(max(1, math.ceil(span / FRAME_SECONDS - 1e-9)))
            else:
                move = float(np.max(np.abs(q[i + 1] - q[i]))) if len(q) > 1 else 0.0
                counts.append(max(1, math.ceil(move / FRAME_RADIANS - 1e-9)))
        total = sum(counts)
        if total > MAX_FRAMES:  # thin out evenly, keeping a frame a segment at least
            counts = [max(1, c * MAX_FRAMES // total) for c in counts]
        sampler = _Sampler(traj) if times and traj.timing.samples else None
        frames = [Frame(tuple(q[0].tolist()), 0, 0, 0.0 if times else None, 0, 0)]
        done_step = 0
        for i, count in enumerate(counts):
            end = traj.waypoints[i + 1]
            # steps without motion between the last step and this one: a frame each
            for k in range(done_step + 1, end.step):
                frames.append(self._hold(frames[-1], k))
            done_step = max(done_step, end.step)
            inside = sits[i + 1] - (1 if (i, i + 1) in arcs else 0)
            for j in range(1, count + 1):
                u = j / count
                at_end = j == count
                if times:
                    t = times[i] + u * (times[i + 1] - times[i])
                    if at_end:
                        point = q[i + 1]
                    elif sampler is not None:
                        point = sampler.at(t)
                    else:
                        point = q[i] + u * (q[i + 1] - q[i])
                else:
                    t = None
                    point = q[i + 1] if at_end else q[i] + u * (q[i + 1] - q[i])
                frames.append(
                    Frame(
                        q=tuple(float(x) for x in point),
                        step=end.step,
                        situation=sits[i + 1] if at_end else inside,
                        t=None if t is None else float(t),
                        segment=i + 1,
                        waypoint=i + 1 if at_end else None,
                    )
                )
        for k in range(done_step + 1, self.n + 1):  # steps without motion at the end
            frames.append(self._hold(frames[-1], k))
        return frames

    @staticmethod
    def _hold(last: Frame, step: int) -> Frame:
        """A step whose action does not move the robot: it stands where it is in s(step)."""
        return Frame(last.q, step, step, last.t, last.segment, last.waypoint)

    def _first_frames(self) -> tuple[int, ...]:
        """For each step 0..n the first frame of it (the frame before, for a step without
        frames)."""
        out: list[int] = []
        for k in range(self.n + 1):
            found = next((i for i, f in enumerate(self.frames) if f.step >= k), None)
            out.append(len(self.frames) - 1 if found is None else found)
        return tuple(out)

    # ------------------------------------------------------------------ what holds

    def holding(self, index: int) -> frozenset[str]:
        """The shared atoms true in the frame's situation."""
        return self.sit.valuations[self.frames[index].situation]

    def present(self, index: int) -> frozenset[str]:
        """The movable obstacles present in the frame's situation."""
        return self.sit.present[self.frames[index].situation]

    def lit(self, index: int) -> frozenset[str]:
        """The objects a `hand_near` label that holds refers to."""
        atoms = self.holding(index)
        return frozenset(
            la.object for la in self.world.labels if la.kind == "hand_near" and la.atom in atoms
        )

    # ------------------------------------------------------------------ pick and place

    def _check_held(self) -> None:
        """A pick-and-place trajectory must say what the hand holds wherever the theory
        holds something (the grasp is not in the theory)."""
        names = {m.name for m in self.pick.movables}
        for index, w in enumerate(self.traj.waypoints):
            holding = {a[len("holding("):-1] for a in self.traj.labels[index]
                       if a.startswith("holding(")} if self.traj.labels else set()
            held = self.traj.held[index] if self.traj.held else None
            if holding and (held is None or held.object not in holding):
                raise CpmpError(
                    f"waypoint {index} (step {w.step}): the hand holds "
                    f"{', '.join(sorted(holding))}, but the trajectory does not record the "
                    "grasp (a file written before `held` was recorded: plan it again)")
            if held is not None and held.object not in names:
                raise CpmpError(f"waypoint {index}: the trajectory holds {held.object!r}, "
                                "which is not a movable object of the world")

    def object_poses(self, index: int) -> dict[str, Any]:
        """The 4x4 world transform of every movable object in frame `index`: in the hand
        (the hand link's frame times the recorded grasp) or resting at the pose the frame's
        situation gives it (`at(O,P)`); an object neither held nor at a pose is left out."""


        if self.pick is None:
            return {}
        frame = self.frames[index]
        at = frame.waypoint if frame.waypoint is not None else frame.segment
        held = self.traj.held[at] if self.traj.held else None
        out: dict[str, Any] = {}
        if held is not None:
            if self._kin is None:
                self._kin = Kinematics(self.world.robot)
            kin = self._kin
            hand = kin.link_transforms(np.asarray(frame.q)[None, :])[0, kin.hand_index + 1]
            out[held.object] = hand @ transform(held.xyz, held.rpy)
        atoms = self.holding(index)
        for movable in self.pick.movables:
            if movable.name in out:
                continue
            for pose in self.pick.poses_of(movable):
                if f"at({movable.name},{pose.name})" in atoms:
                    out[movable.name] = self.pick.object_matrix(movable, pose)
                    break
        return out

    def caption(self, index: int) -> str:
        """The frame's caption (Markdown): the step and its action, where in time, what
        holds."""
        frame = self.frames[index]
        if frame.step == 0:
            head = "**Start** (situation s0)"
        elif frame.step <= self.n:
            head = f"**Step {frame.step} of {self.n}: `{self.traj.plan[frame.step - 1]}`**"
        else:
            head = f"**After the plan** (step {frame.step})"
        where = []
        if frame.t is not None:
            where.append(f"t = {frame.t:.2f} s of {self.traj.timing.duration:.2f} s")
        count = len(self.traj.waypoints)
        if frame.waypoint is not None:
            where.append(f"waypoint {frame.waypoint} of {count - 1}")
        else:
            where.append(f"between waypoints {frame.segment - 1} and {frame.segment}")
        atoms = sorted(self.holding(index))
        holds = ", ".join(f"`{a}`" for a in atoms) if atoms else "none"
        present = sorted(self.present(index))
        lines = [head, " · ".join(where), f"shared fluents true: {holds}"]
        if self.world.movable_obstacles:
            lines.append("present: " + (", ".join(f"`{o}`" for o in present) or "none"))
        return "\n\n".join(lines)

    def step_text(self, step: int) -> str:
        if step == 0:
            return "start"
        return self.traj.plan[step - 1] if step <= self.n else "after the plan"


class _Sampler:
    """Positions of a timed trajectory between its samples (linear in time between two
    samples: at 100 Hz far finer than a frame)."""

    def __init__(self, traj: Any) -> None:
        samples = traj.timing.samples
        self.t = np.array([s.t for s in samples], dtype=float)
        self.q = np.array([s.q for s in samples], dtype=float)

    def at(self, t: float) -> Any:
        return np.array([np.interp(t, self.t, self.q[:, j]) for j in range(self.q.shape[1])])


def load_model(
    traj_path: str | Path, world_path: str | None = None, theory_path: str | None = None
) -> ViewModel:
    """Read the trajectory, its world and theory, and make the model."""






    traj_file = Path(traj_path)
    traj = read_trajectory(traj_file)
    world_file = (
        Path(world_path)
        if world_path
        else _resolve(traj.world, traj_file, "world", "--world WORLD.toml")
    )
    theory_file = (
        Path(theory_path)
        if theory_path
        else _resolve(traj.theory, traj_file, "theory", "--theory THEORY.sc")
    )
    if not theory_file.is_file():
        raise CpmpError(f"{theory_file}: no such file")
    world = load_world(world_file)
    theory = sitcalc.load(str(theory_file))
    pick = load_pick_world(world_file, world) if has_movables(world_file) else None
    return ViewModel(traj, world, theory, pick)


