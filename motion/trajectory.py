"""The trajectory file: a joint-space path decoded from a CPMP plan (JSON).

A trajectory is a list of waypoints (joint values), each tagged with the plan step it
belongs to:

* step 0: the configuration before the first action (the start) and nothing else; moves
  after the last action (none are made today) would carry step `len(plan) + 1`;
* step k (1-based): the waypoints that move the robot to realize action k, i.e. the path
  inside state k-1 to the start of the chosen transition and across it. `action` is the
  action's text (`push(key1)`); actions that do not move the robot have no waypoints.
* `action` is None for the moves before/after the plan.

`transitions` lists `(step, i, j)`: the waypoints `i` and `i + 1 == j` are the two ends of the
roadmap transition arc of step `step`, where the label (the shared valuation) changes. Every
other consecutive pair of waypoints keeps the label.

Format (version 1)::

    {"format": "cpmp-trajectory", "version": 1,
     "theory": "...", "world": "...", "joint_names": [...],
     "plan": ["push(key1)", ...],
     "waypoints": [{"q": [..], "step": 0, "action": null}, ...],
     "transitions": [[1, 4, 5], ...],
     "labels": [["touching(key1)"], ...]    # optional: shared atoms true at each waypoint
    }

Readers ignore keys they do not know; writers add keys, never change them.
"""

from __future__ import annotations

import json
from dataclasses import field
from pathlib import Path
from typing import Any

from sitcalc.errors import CpmpError
from sitcalc.frozen import frozen

FORMAT = "cpmp-trajectory"
VERSION = 1


@frozen
class Waypoint:
    q: tuple[float, ...]
    step: int
    action: str | None


@frozen
class Trajectory:
    joint_names: tuple[str, ...]
    waypoints: tuple[Waypoint, ...]
    plan: tuple[str, ...]
    theory: str
    world: str
    transitions: tuple[tuple[int, int, int], ...]
    # optional: the shared atoms true at each waypoint (empty: not recorded)
    labels: tuple[tuple[str, ...], ...] = field(default=())

    def waypoints_of_step(self, step: int) -> tuple[int, ...]:
        """Indices of the waypoints tagged with `step`."""
        return tuple(i for i, w in enumerate(self.waypoints) if w.step == step)

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {
            "format": FORMAT,
            "version": VERSION,
            "theory": self.theory,
            "world": self.world,
            "joint_names": list(self.joint_names),
            "plan": list(self.plan),
            "waypoints": [
                {"q": [float(x) for x in w.q], "step": w.step, "action": w.action}
                for w in self.waypoints
            ],
            "transitions": [list(t) for t in self.transitions],
        }
        if self.labels:
            data["labels"] = [list(lab) for lab in self.labels]
        return data

    @staticmethod
    def from_json(data: dict[str, Any], file: str = "<trajectory>") -> Trajectory:
        try:
            if data.get("format", FORMAT) != FORMAT:
                raise ValueError(f"not a {FORMAT} file (format {data.get('format')!r})")
            waypoints = tuple(
                Waypoint(
                    q=tuple(float(x) for x in w["q"]),
                    step=int(w["step"]),
                    action=None if w.get("action") is None else str(w["action"]),
                )
                for w in data["waypoints"]
            )
            transitions = tuple(
                (int(s), int(i), int(j)) for s, i, j in data.get("transitions", [])
            )
            labels = tuple(tuple(str(a) for a in lab) for lab in data.get("labels", []))
            return Trajectory(
                joint_names=tuple(str(n) for n in data["joint_names"]),
                waypoints=waypoints,
                plan=tuple(str(a) for a in data["plan"]),
                theory=str(data.get("theory", "")),
                world=str(data.get("world", "")),
                transitions=transitions,
                labels=labels,
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise CpmpError(f"{file}: not a valid trajectory file: {exc}") from exc


def write_trajectory(path: str | Path, traj: Trajectory) -> None:
    """Write `traj` as JSON (one object, indented)."""
    Path(path).write_text(json.dumps(traj.to_json(), indent=1) + "\n", encoding="utf-8")


def read_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory file written by `write_trajectory`."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise CpmpError(f"{path}: cannot read trajectory: {exc.strerror}") from exc
    except json.JSONDecodeError as exc:
        raise CpmpError(f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}") from exc
    if not isinstance(data, dict):
        raise CpmpError(f"{path}: not a valid trajectory file: expected a JSON object")
    return Trajectory.from_json(data, str(path))
