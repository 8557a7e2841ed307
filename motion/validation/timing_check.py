"""The check of a timed trajectory (`check_timing`): times, limits, segment durations and
the samples against the world's velocity and acceleration limits."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from motion.decoding.timing import Limits, Sample, minimum_duration
from motion.decoding.trajectory import Trajectory
from motion.errors import ValidationError

# --------------------------------------------------------------------------- timing

TIME_TOLERANCE = 1e-6  # seconds
PATH_TOLERANCE = 1e-6  # radians: a sample's distance from its segment
LIMIT_TOLERANCE = 1e-6  # relative


def _fail_timing(traj: Trajectory, index: int, message: str) -> ValidationError:
    w = traj.waypoints[index]
    plan = traj.plan
    head = (
        f"plan step {w.step} ({plan[w.step - 1]})" if 1 <= w.step <= len(plan) else f"step {w.step}"
    )
    return ValidationError(f"{head}, waypoint {index}: timing: {message}")


def check_timing(traj: Trajectory, limits: Limits) -> int:
    """Check a timed trajectory against the world's `limits` (see the module docstring);
    the number of samples checked. Raises `ValidationError`."""
    timing = traj.timing
    assert timing is not None
    times = np.asarray(timing.times, dtype=float)
    q = np.array([w.q for w in traj.waypoints], dtype=float)
    if len(times) != len(q):
        raise ValidationError(f"timing: {len(times)} waypoint times for {len(q)} waypoints")
    if len(times) == 0:
        return 0
    if abs(times[0]) > TIME_TOLERANCE:
        raise _fail_timing(traj, 0, f"the first waypoint is at {times[0]:g} s, not at 0")
    if abs(timing.duration - times[-1]) > TIME_TOLERANCE:
        raise ValidationError(
            f"timing: the duration {timing.duration:g} s is not the last "
            f"waypoint's time {times[-1]:g} s"
        )
    vmax = np.asarray(limits.velocity, dtype=float)
    amax = np.asarray(limits.acceleration, dtype=float)
    _check_timed_limits(timing.limits, vmax, amax)
    _check_segment_times(traj, times, q, limits)
    samples = timing.samples
    if not samples:
        return 0
    at_rest = _check_samples(samples, times, q, vmax, amax)
    missing = sorted(set(range(len(q))) - at_rest)
    if missing:
        raise _fail_timing(
            traj,
            missing[0],
            "no sample at rest at the waypoint (every waypoint is a corner of the path)",
        )
    return len(samples)


def _check_timed_limits(used: Limits, vmax: np.ndarray, amax: np.ndarray) -> None:
    """The limits the trajectory was timed with are within the world's."""
    for name, mine, world in (
        ("velocity", used.velocity, vmax),
        ("acceleration", used.acceleration, amax),
    ):
        if len(mine) != len(world) or np.any(np.asarray(mine) > world * (1 + LIMIT_TOLERANCE)):
            raise ValidationError(
                f"timing: the trajectory was timed with the {name} limits "
                f"{list(mine)}, beyond the world's {world.tolist()}"
            )


def _check_segment_times(traj: Trajectory, times: np.ndarray, q: np.ndarray,
                         limits: Limits) -> None:
    """Time goes forward, and no segment is faster than the limits allow."""
    for k in range(len(q) - 1):
        span = times[k + 1] - times[k]
        if span < -TIME_TOLERANCE:
            raise _fail_timing(
                traj, k + 1, f"time goes back from {times[k]:g} s to {times[k + 1]:g} s"
            )
        least = minimum_duration(q[k + 1] - q[k], limits)
        if span < least * (1 - LIMIT_TOLERANCE) - TIME_TOLERANCE:
            raise _fail_timing(
                traj,
                k + 1,
                f"the segment from waypoint {k} takes {span:.4g} s, "
                f"but the limits need at least {least:.4g} s",
            )


def _check_sample(
    n: int,
    sample: Sample,
    previous: Sample | None,
    times: np.ndarray,
    q: np.ndarray,
    vmax: np.ndarray,
    amax: np.ndarray,
) -> None:
    """Check sample `n` (after `previous`) on its own; raises `ValidationError`."""
    t = sample.t
    sq, sv, sa = (np.asarray(x, dtype=float) for x in (sample.q, sample.qd, sample.qdd))
    where = f"timing: sample {n} (t = {t:g} s)"
    if sq.shape != q[0].shape or sv.shape != sq.shape or sa.shape != sq.shape:
        raise ValidationError(
            f"{where}: {len(sample.q)} joint values, the trajectory has {q.shape[1]}"
        )
    if t < -TIME_TOLERANCE or t > times[-1] + TIME_TOLERANCE:
        raise ValidationError(f"{where}: outside the trajectory's 0 .. {times[-1]:g} s")
    if previous is not None and t < previous.t - TIME_TOLERANCE:
        raise ValidationError(f"{where}: time goes back from {previous.t:g} s")
    if np.any(np.abs(sv) > vmax * (1 + LIMIT_TOLERANCE) + 1e-9):
        raise ValidationError(f"{where}: velocity {sv.tolist()} beyond the limits {vmax.tolist()}")
    if np.any(np.abs(sa) > amax * (1 + LIMIT_TOLERANCE) + 1e-9):
        raise ValidationError(
            f"{where}: acceleration {sa.tolist()} beyond the limits {amax.tolist()}"
        )
    # the segment it is on: the last waypoint at or before t whose segment reaches t
    k = int(np.searchsorted(times, t + TIME_TOLERANCE, side="right")) - 1
    k = min(max(k, 0), len(q) - 1)
    # (or the one before, for a sample a rounding before waypoint k's time)
    off = min(_distance_to_segment(sq, q[j], q[min(j + 1, len(q) - 1)]) for j in {max(k - 1, 0), k})
    if off > PATH_TOLERANCE:
        raise ValidationError(
            f"{where}: {off:.3g} rad off the path between waypoints "
            f"{k} and {min(k + 1, len(q) - 1)}"
        )
    if previous is not None:
        dt = t - previous.t
        moved = sq - np.asarray(previous.q)
        mean = dt * (sv + np.asarray(previous.qd)) / 2
        slack = amax * dt * dt + PATH_TOLERANCE
        if np.any(np.abs(moved - mean) > slack):
            raise ValidationError(
                f"{where}: the positions do not follow the velocities "
                f"(moved {moved.tolist()} in {dt:g} s)"
            )


def _check_samples(
    samples: Sequence[Sample],
    times: np.ndarray,
    q: np.ndarray,
    vmax: np.ndarray,
    amax: np.ndarray,
) -> set[int]:
    """Check every sample (`_check_sample`'s conditions, all samples at once; the first one
    that fails is checked again on its own, which words the failure); the waypoints with a
    sample at rest on them."""
    dof = q.shape[1]
    if any(len(s.q) != dof or len(s.qd) != dof or len(s.qdd) != dof for s in samples):
        previous = None
        for n, sample in enumerate(samples):
            _check_sample(n, sample, previous, times, q, vmax, amax)
            previous = sample
    t = np.array([s.t for s in samples], dtype=float)
    sq = np.array([s.q for s in samples], dtype=float)
    sv = np.array([s.qd for s in samples], dtype=float)
    sa = np.array([s.qdd for s in samples], dtype=float)
    bad = (t < -TIME_TOLERANCE) | (t > times[-1] + TIME_TOLERANCE)
    bad[1:] |= t[1:] < t[:-1] - TIME_TOLERANCE
    bad |= np.any(np.abs(sv) > vmax * (1 + LIMIT_TOLERANCE) + 1e-9, axis=1)
    bad |= np.any(np.abs(sa) > amax * (1 + LIMIT_TOLERANCE) + 1e-9, axis=1)
    last = len(q) - 1
    k = np.clip(np.searchsorted(times, t + TIME_TOLERANCE, side="right") - 1, 0, last)
    before = np.maximum(k - 1, 0)
    off = np.minimum(
        _distances_to_segments(sq, q[before], q[np.minimum(before + 1, last)]),
        _distances_to_segments(sq, q[k], q[np.minimum(k + 1, last)]),
    )
    # (a hair tighter than the tolerance: the sums round differently from _check_sample's)
    bad |= off > PATH_TOLERANCE * (1 - 1e-9)
    dt = t[1:] - t[:-1]
    moved = sq[1:] - sq[:-1]
    mean = dt[:, None] * (sv[1:] + sv[:-1]) / 2
    slack = amax * dt[:, None] * dt[:, None] + PATH_TOLERANCE
    bad[1:] |= np.any(np.abs(moved - mean) > slack, axis=1)
    for n in np.flatnonzero(bad).tolist():
        _check_sample(n, samples[n], samples[n - 1] if n else None, times, q, vmax, amax)
    still = ~np.any(np.abs(sv) > 1e-6, axis=1)
    at_rest: set[int] = set()
    for j in range(len(q)):
        on = (np.abs(times[j] - t) <= TIME_TOLERANCE) & still
        if np.any(on & (np.max(np.abs(sq - q[j]), axis=1) <= PATH_TOLERANCE)):
            at_rest.add(j)
    return at_rest


def _distances_to_segments(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """`_distance_to_segment` row by row."""
    d = b - a
    length = np.einsum("ij,ij->i", d, d)
    dot = np.einsum("ij,ij->i", x - a, d)
    s = np.clip(np.divide(dot, length, out=np.zeros_like(dot), where=length != 0), 0.0, 1.0)
    return np.max(np.abs(x - (a + s[:, None] * d)), axis=1)


def _distance_to_segment(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = b - a
    length = float(d @ d)
    s = 0.0 if length == 0 else min(max(float((x - a) @ d) / length, 0.0), 1.0)
    return float(np.max(np.abs(x - (a + s * d))))
