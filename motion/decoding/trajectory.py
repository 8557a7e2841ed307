"""The trajectory file: a joint-space path decoded from a CPMP plan, in time (JSON).

A trajectory is a list of waypoints (joint values), each tagged with the plan step it
belongs to:

* step 0: the configuration before the first action (the start) and nothing else; moves
  after the last action (none are made today) would carry step `len(plan) + 1`;
* step k (1-based): the waypoints that move the robot to realize action k, i.e. the path
  inside state k-1 to the start of the chosen transition and across it. `action` is the
  action's text (`push(key1)`); actions that do not move the robot have no waypoints.
* `action` is None for the moves before/after the plan.

Consecutive waypoints are joined by straight segments in joint space. `transitions` lists
`(step, i, j)`: the waypoints `i` and `i + 1 == j` are the two ends of the roadmap transition
arc of step `step`, where the label (the shared valuation) changes. Every other segment keeps
the label. `labels` (optional) gives the shared atoms true at each waypoint; `held`
(optional, pick-and-place plans) the object the hand holds there and by which grasp. `timing`
(optional, motion/decoding/timing.py) gives the time of each waypoint under the robot's velocity and
acceleration limits, and samples for a controller.

The file's schema is documented in docs/cpmp.md, "Trajectory file". Version 2 keys every
record (`{"step": 1, "from": 4, "to": 5}`, a waypoint's own `labels` and `t`); version 1
(unkeyed arrays: `"transitions": [[1, 4, 5]]`, `"labels": [[...], ...]` beside the
waypoints) is still read. Readers ignore keys they do not know; a file of a later version is
refused with a message that says so.
"""

from __future__ import annotations

import json
from dataclasses import field
from pathlib import Path
from typing import Any

from motion.decoding.timing import Limits, Sample, Timing
from sitcalc.errors import CpmpError
from sitcalc.frozen import frozen

FORMAT = "cpmp-trajectory"
VERSION = 2
READS = (1, 2)  # the versions `from_json` reads


@frozen
class Waypoint:
    q: tuple[float, ...]
    step: int
    action: str | None


@frozen
class Held:
    """What the hand holds at a waypoint: `object`, by the grasp named `grasp`, whose `xyz`
    and `rpy` place the object's frame in the hand link's frame (motion/pickplace/world.py's
    Grasp)."""

    object: str
    grasp: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]

    def to_json(self) -> dict[str, Any]:
        return {"object": self.object, "grasp": self.grasp, "xyz": list(self.xyz),
                "rpy": list(self.rpy)}

    @staticmethod
    def from_json(data: Any) -> Held | None:
        if data is None:
            return None
        xyz, rpy = (tuple(float(x) for x in data[key]) for key in ("xyz", "rpy"))
        if len(xyz) != 3 or len(rpy) != 3:
            raise ValueError("a held object's xyz and rpy have three numbers each")
        return Held(str(data["object"]), str(data["grasp"]), xyz, rpy)  # type: ignore[arg-type]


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
    # optional: the waypoints in time (motion.decoding.timing.time_parameterize)
    timing: Timing | None = None
    # optional: what the hand holds at each waypoint (empty: nothing is ever held)
    held: tuple[Held | None, ...] = field(default=())

    def waypoints_of_step(self, step: int) -> tuple[int, ...]:
        """Indices of the waypoints tagged with `step`."""
        return tuple(i for i, w in enumerate(self.waypoints) if w.step == step)

    def situations(self) -> tuple[int, ...]:
        """The situation the robot is in at each waypoint: `s(k-1)` for the waypoints of step
        k up to its transition's first end, `s(k)` from the transition's second end on (the
        label change is the moment the action happens); step 0 is in `s0`, moves after the
        plan in `s(n)`. (motion/validation/validate.py replays in the same situations.)"""
        after = {step: j for step, _i, j in self.transitions}
        n = len(self.plan)
        out: list[int] = []
        for index, w in enumerate(self.waypoints):
            if w.step == 0:
                out.append(0)
            elif w.step > n:
                out.append(n)
            elif w.step in after and index >= after[w.step]:
                out.append(w.step)
            else:
                out.append(w.step - 1)
        return tuple(out)

    @property
    def times(self) -> tuple[float, ...]:
        """The time of each waypoint (empty when the trajectory is not timed)."""
        return self.timing.times if self.timing is not None else ()

    def to_json(self) -> dict[str, Any]:
        waypoints: list[dict[str, Any]] = []
        times = self.times
        for index, w in enumerate(self.waypoints):
            record: dict[str, Any] = {
                "q": [float(x) for x in w.q],
                "step": w.step,
                "action": w.action,
            }
            if self.labels:
                record["labels"] = list(self.labels[index])
            if self.held and self.held[index] is not None:
                record["held"] = self.held[index].to_json()  # type: ignore[union-attr]
            if times:
                record["t"] = times[index]
            waypoints.append(record)
        data: dict[str, Any] = {
            "format": FORMAT,
            "version": VERSION,
            "theory": self.theory,
            "world": self.world,
            "joint_names": list(self.joint_names),
            "plan": list(self.plan),
            "waypoints": waypoints,
            "transitions": [{"step": s, "from": i, "to": j} for s, i, j in self.transitions],
        }
        if self.timing is not None:
            timing = self.timing
            data["timing"] = {
                "method": timing.method,
                "duration": timing.duration,
                "rest_at_waypoints": True,
                "limits": timing.limits.to_json(),
                "rate": timing.rate,
            }
            data["samples"] = [
                {"t": s.t, "q": list(s.q), "qd": list(s.qd), "qdd": list(s.qdd)}
                for s in timing.samples
            ]
        return data

    @staticmethod
    def from_json(data: dict[str, Any], file: str = "<trajectory>") -> Trajectory:
        try:
            version = _version(data, file)
            records = data["waypoints"]
            return Trajectory(
                joint_names=tuple(str(n) for n in data["joint_names"]),
                waypoints=tuple(_waypoint(w) for w in records),
                plan=tuple(str(a) for a in data["plan"]),
                theory=str(data.get("theory", "")),
                world=str(data.get("world", "")),
                transitions=tuple(_transition(t) for t in data.get("transitions", [])),
                labels=_labels(version, data, records),
                timing=_timing(data, records) if version >= 2 else None,
                held=(tuple(Held.from_json(w.get("held")) for w in records)
                      if any(w.get("held") is not None for w in records) else ()),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            what = f"missing key {exc}" if isinstance(exc, KeyError) else str(exc)
            raise CpmpError(f"{file}: not a valid trajectory file: {what}") from exc


def _version(data: dict[str, Any], file: str) -> int:
    """The file's format version, one this cpmp reads (a newer one is named as such)."""
    if data.get("format", FORMAT) != FORMAT:
        raise ValueError(f"not a {FORMAT} file (format {data.get('format')!r})")
    version = data.get("version", 1)
    if not isinstance(version, int) or isinstance(version, bool):
        raise ValueError(f"version {version!r} is not a whole number")
    if version > VERSION:
        raise CpmpError(
            f"{file}: trajectory format version {version} was written by a newer cpmp; "
            f"this one reads versions {', '.join(map(str, READS))}"
        )
    if version < 1:
        raise ValueError(f"unknown version {version}")
    return version


def _waypoint(record: dict[str, Any]) -> Waypoint:
    action = record.get("action")
    return Waypoint(q=tuple(float(x) for x in record["q"]), step=int(record["step"]),
                    action=None if action is None else str(action))


def _labels(version: int, data: dict[str, Any],
            records: list[dict[str, Any]]) -> tuple[tuple[str, ...], ...]:
    """The labels true at each waypoint: a top-level list in version 1, per waypoint later."""
    if version == 1:
        return tuple(tuple(str(a) for a in lab) for lab in data.get("labels", []))
    if records and all("labels" in w for w in records):
        return tuple(tuple(str(a) for a in w["labels"]) for w in records)
    return ()


def _transition(record: Any) -> tuple[int, int, int]:
    if isinstance(record, dict):  # version 2
        return int(record["step"]), int(record["from"]), int(record["to"])
    step, i, j = record  # version 1: [step, from, to]
    return int(step), int(i), int(j)


def _timing(data: dict[str, Any], records: list[dict[str, Any]]) -> Timing | None:
    timing = data.get("timing")
    if timing is None:
        return None
    samples = tuple(
        Sample(
            t=float(s["t"]),
            q=tuple(float(x) for x in s["q"]),
            qd=tuple(float(x) for x in s["qd"]),
            qdd=tuple(float(x) for x in s["qdd"]),
        )
        for s in data.get("samples", [])
    )
    return Timing(
        times=tuple(float(w["t"]) for w in records),
        limits=Limits.from_json(timing["limits"]),
        duration=float(timing["duration"]),
        rate=float(timing.get("rate", 0.0)),
        samples=samples,
        method=str(timing.get("method", "")),
    )


def dumps(data: dict[str, Any]) -> str:
    """The JSON text of a trajectory: one top-level key a line, one record (waypoint,
    transition, sample) a line, so the file reads and diffs well and stays small."""
    lines = ["{"]
    items = list(data.items())
    for n, (key, value) in enumerate(items):
        comma = "," if n < len(items) - 1 else ""
        if isinstance(value, list) and value and isinstance(value[0], dict | list):
            lines.append(f" {json.dumps(key)}: [")
            last = len(value) - 1
            lines.extend(
                f"  {json.dumps(x)}" + ("," if i < last else "") for i, x in enumerate(value)
            )
            lines.append(" ]" + comma)
        else:
            lines.append(f" {json.dumps(key)}: {json.dumps(value)}{comma}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def write_trajectory(path: str | Path, traj: Trajectory) -> None:
    """Write `traj` as JSON (one object, one record a line); the folder is made if needed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(dumps(traj.to_json()), encoding="utf-8")


def read_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory file (version 1 or 2)."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise CpmpError(f"{path}: cannot read trajectory: {exc.strerror}") from exc
    except json.JSONDecodeError as exc:
        raise CpmpError(f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}") from exc
    except UnicodeDecodeError:
        raise CpmpError(f"{path}: not a valid trajectory file: not UTF-8 text") from None
    if not isinstance(data, dict):
        raise CpmpError(f"{path}: not a valid trajectory file: expected a JSON object")
    return Trajectory.from_json(data, str(path))
