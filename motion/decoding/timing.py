"""Time parameterization: a decoded trajectory in time, under velocity, acceleration (and
optionally jerk) limits, so that a controller can run it.

The waypoints of a trajectory are joined by straight segments in joint space, and it is
that piecewise-linear path which `motion.validation.validate` replays and proves collision-free. A
corner of such a path can only be taken at rest (any speed through it would need an infinite
acceleration), so the timed trajectory stops at every waypoint and moves along each segment
with the time-optimal rest-to-rest profile under the limits. Ruckig computes those profiles
(phase-synchronized: every joint follows the same normalized profile, so the motion stays on
the straight segment); with jerk limits they are jerk-limited, without them trapezoidal in
velocity. Blending the corners (toppra on a spline through the waypoints) would be faster but
would leave the validated path.

Limits (`limits_of`), joint by joint: the world's `[limits]` table (docs/world.md), else the
URDF's `<limit velocity="...">` for the velocity, else `DEFAULT_VELOCITY` and
`DEFAULT_ACCELERATION`; no jerk limit unless the world gives one.

`time_parameterize(traj, limits, rate)` returns the trajectory with a `Timing`: the time of
every waypoint, the limits, the duration and (`rate` > 0) samples `(t, q, qd, qdd)` at
`rate` Hz, each segment's end included, for a controller that takes a dense stream.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

from motion.errors import MotionError
from sitcalc.frozen import frozen

if TYPE_CHECKING:
    import numpy as np

    from motion.decoding.trajectory import Trajectory
    from motion.world import World

DEFAULT_VELOCITY = 1.0  # rad/s (m/s for a prismatic joint)
DEFAULT_ACCELERATION = 2.0  # rad/s^2
DEFAULT_RATE = 100.0  # Hz: samples written with a timed trajectory
METHOD = "ruckig"
DIGITS = 6  # decimals kept of a sample's values (t, q, qd, qdd): a microradian


@frozen
class Limits:
    """Per joint (configuration order): the largest velocity, acceleration and jerk (None:
    no jerk limit). `source` says where each came from, e.g. `velocity: URDF`."""

    velocity: tuple[float, ...]
    acceleration: tuple[float, ...]
    jerk: tuple[float, ...] | None = None
    source: tuple[tuple[str, str], ...] = ()

    def to_json(self) -> dict[str, object]:
        return {
            "velocity": list(self.velocity),
            "acceleration": list(self.acceleration),
            "jerk": None if self.jerk is None else list(self.jerk),
            "source": dict(self.source),
        }

    @staticmethod
    def from_json(data: dict[str, object]) -> Limits:
        jerk = data.get("jerk")
        source = data.get("source") or {}
        return Limits(
            velocity=tuple(float(v) for v in data["velocity"]),  # type: ignore[attr-defined]
            acceleration=tuple(float(v) for v in data["acceleration"]),  # type: ignore[attr-defined]
            jerk=None if jerk is None else tuple(float(v) for v in jerk),  # type: ignore[attr-defined]
            source=tuple((str(k), str(v)) for k, v in source.items()),  # type: ignore[attr-defined]
        )


@frozen
class Sample:
    """The state at time `t`: joint positions, velocities and accelerations."""

    t: float
    q: tuple[float, ...]
    qd: tuple[float, ...]
    qdd: tuple[float, ...]


@frozen
class Timing:
    """`times[i]`: when the robot is (at rest) at waypoint i; `duration` = `times[-1]`;
    `samples` at `rate` Hz (empty when `rate` is 0)."""

    times: tuple[float, ...]
    limits: Limits
    duration: float
    rate: float = 0.0
    samples: tuple[Sample, ...] = ()
    method: str = METHOD


# --------------------------------------------------------------------------- limits


def urdf_velocities(path: str, joint_names: Sequence[str]) -> dict[str, float]:
    """`<limit velocity="...">` of the named joints of a URDF file (positive values only:
    URDF writers put 0 for "not given")."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return {}
    wanted = set(joint_names)
    out: dict[str, float] = {}
    for joint in root.iter("joint"):
        name = joint.get("name", "")
        limit = joint.find("limit")
        if name not in wanted or limit is None or limit.get("velocity") is None:
            continue
        try:
            value = float(limit.get("velocity", ""))
        except ValueError:
            continue
        if math.isfinite(value) and value > 0:
            out[name] = value
    return out


def limits_of(world: World) -> Limits:
    """The limits of the world's robot (see the module docstring for the order)."""
    dof = world.robot.dof
    given = world.limits
    source: dict[str, str] = {}
    if given.velocity is not None:
        velocity = tuple(given.velocity)
        source["velocity"] = "world [limits]"
    else:
        found: dict[str, float] = {}
        if world.robot.urdf is not None and world.robot.joint_names:
            found = urdf_velocities(world.robot.urdf, world.robot.joint_names)
        names = world.robot.joint_names or ("",) * dof
        velocity = tuple(found.get(name, DEFAULT_VELOCITY) for name in names)
        if found and len(found) == dof:
            source["velocity"] = "URDF"
        elif found:
            source["velocity"] = f"URDF, default {DEFAULT_VELOCITY:g} for the joints without"
        else:
            source["velocity"] = f"default {DEFAULT_VELOCITY:g}"
    if given.acceleration is not None:
        acceleration = tuple(given.acceleration)
        source["acceleration"] = "world [limits]"
    else:
        acceleration = (DEFAULT_ACCELERATION,) * dof
        source["acceleration"] = f"default {DEFAULT_ACCELERATION:g}"
    jerk = None if given.jerk is None else tuple(given.jerk)
    source["jerk"] = "world [limits]" if jerk is not None else "none"
    return Limits(velocity, acceleration, jerk, tuple(source.items()))


def minimum_duration(delta: Sequence[float], limits: Limits) -> float:
    """A lower bound of a rest-to-rest move by `delta`: the slowest joint's time-optimal
    move under its velocity and acceleration limits (a jerk limit only adds time)."""
    longest = 0.0
    for d, v, a in zip(delta, limits.velocity, limits.acceleration, strict=True):
        d = abs(float(d))
        t = d / v + v / a if d >= v * v / a else 2.0 * math.sqrt(d / a)
        longest = max(longest, t)
    return longest


# --------------------------------------------------------------------------- profiles


class _Segments:
    """One ruckig profile per segment between consecutive waypoints."""

    def __init__(self, q: np.ndarray, limits: Limits) -> None:
        import numpy as np

        try:
            import ruckig
        except ImportError:  # pragma: no cover - ruckig is a motion dependency
            raise MotionError(
                "time parameterization needs ruckig (pip install ruckig, or the motion extra)"
            ) from None
        dof = q.shape[1]
        if len(limits.velocity) != dof or len(limits.acceleration) != dof:
            raise MotionError(
                f"the limits are for {len(limits.velocity)} joints, the trajectory has {dof}"
            )
        self.q = q
        otg = ruckig.Ruckig(dof)
        self.profiles: list[object | None] = []
        self.durations: list[float] = []
        for a, b in zip(q[:-1], q[1:], strict=True):
            if np.array_equal(a, b):
                self.profiles.append(None)
                self.durations.append(0.0)
                continue
            inp = ruckig.InputParameter(dof)
            inp.current_position = a.tolist()
            inp.target_position = b.tolist()
            inp.max_velocity = list(limits.velocity)
            inp.max_acceleration = list(limits.acceleration)
            inp.max_jerk = [math.inf] * dof if limits.jerk is None else list(limits.jerk)
            inp.synchronization = ruckig.Synchronization.Phase
            profile = ruckig.Trajectory(dof)
            result = otg.calculate(inp, profile)
            if result not in (ruckig.Result.Working, ruckig.Result.Finished):
                raise MotionError(f"ruckig found no profile for a segment: {result}")
            self.profiles.append(profile)
            self.durations.append(float(profile.duration))

    def at(self, segment: int, t: float) -> tuple[list[float], list[float], list[float]]:
        profile = self.profiles[segment]
        if profile is None:
            zero = [0.0] * self.q.shape[1]
            return self.q[segment].tolist(), zero, list(zero)
        p, v, a = profile.at_time(min(max(t, 0.0), self.durations[segment]))  # type: ignore[attr-defined]
        return list(p), list(v), list(a)


def _round(values: Sequence[float]) -> tuple[float, ...]:
    return tuple([round(float(x), DIGITS) + 0.0 for x in values])


def time_parameterize(traj: Trajectory, limits: Limits, rate: float = DEFAULT_RATE) -> Trajectory:
    """`traj` with a `Timing` (see the module docstring); `rate` 0 writes no samples."""
    if not rate >= 0 or not math.isfinite(rate):
        raise MotionError(f"the sample rate must be a non-negative number of Hz, not {rate}")
    if not traj.waypoints:
        return replace(traj, timing=Timing((), limits, 0.0, rate))
    import numpy as np

    q = np.array([w.q for w in traj.waypoints], dtype=float)
    segments = _Segments(q, limits)
    times = [0.0]
    for d in segments.durations:
        times.append(times[-1] + d)
    samples: list[Sample] = []
    if rate > 0:
        dt = 1.0 / rate
        for k, d in enumerate(segments.durations):
            if d == 0.0 and k > 0:
                continue
            start = times[k]
            count = max(1, math.ceil(d / dt - 1e-9))
            first = 0 if k == 0 else 1
            for j in range(first, count + 1):
                local = min(j * dt, d)
                p, v, a = segments.at(k, local)
                if j == count:  # the segment's end: the waypoint itself, at rest
                    p, v, a = q[k + 1].tolist(), [0.0] * len(p), [0.0] * len(p)
                samples.append(
                    Sample(round(start + local, DIGITS) + 0.0, _round(p), _round(v), _round(a))
                )
        if len(q) == 1:
            samples.append(Sample(0.0, _round(q[0]), (0.0,) * q.shape[1], (0.0,) * q.shape[1]))
    timing = Timing(
        times=tuple(times),
        limits=limits,
        duration=times[-1],
        rate=float(rate),
        samples=tuple(samples),
    )
    return replace(traj, timing=timing)
