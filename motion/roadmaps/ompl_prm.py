"""OMPL's PRM growing the graph, behind plain arrays: `grow_with_ompl` (the roadmap's
`edge_check="inline"` path, and the reference tests/test_prm.py compares `motion.roadmaps.prm`
with) and `ompl_version` (a part of the roadmap cache's key)."""

from __future__ import annotations

import gc
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from motion.errors import MotionError
from motion.progress import Progress

if TYPE_CHECKING:
    from motion.roadmaps.roadmap import SampleSource, Settings


def _ompl_seed(seed: int) -> int:
    """OMPL ignores seed 0; map any integer to 1..2^31-1."""
    return seed % 2147483646 + 1


def _grow_ompl(
    keep: dict[str, Any],
    failure: list[BaseException],
    dof: int,
    lower: np.ndarray,
    upper: np.ndarray,
    settings: Settings,
    source: SampleSource,
    inline: Callable[[np.ndarray, np.ndarray], bool] | None,
    progress: bool | None,
) -> tuple[np.ndarray, list[tuple[int, int]], int]:
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    target = settings.vertices
    ou.setLogLevel(ou.LOG_NONE)  # setSeed complains when an earlier build drew numbers
    ou.RNG.setSeed(_ompl_seed(settings.seed))
    ou.setLogLevel(ou.LOG_WARN)

    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for k in range(dof):
        bounds.setLow(k, float(lower[k]))
        bounds.setHigh(k, float(upper[k]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    keep.update(space=space, bounds=bounds, si=si)

    checker = source.checker

    def is_valid(state: Any) -> bool:  # used only if OMPL asks outside the sampler
        q = np.array([state[k] for k in range(dof)])
        return not bool(checker.contact_arrays(q[None, :]).static[0])

    class BufferSampler(ob.ValidStateSampler):
        def sample(self, state: Any) -> bool:
            if failure:
                return False
            try:
                q = source.next()
            except BaseException as error:  # re-raised after the growth stops
                failure.append(error)
                return False
            for k in range(dof):
                state[k] = q[k]
            return True

        def sampleNear(self, state: Any, near: Any, distance: float) -> bool:  # noqa: N802
            return False

    class Validator(ob.MotionValidator):
        def checkMotion(self, s1: Any, s2: Any) -> bool:  # noqa: N802
            if inline is None or failure:
                return True
            try:
                a = np.array([s1[k] for k in range(dof)])
                b = np.array([s2[k] for k in range(dof)])
                return inline(a, b)
            except BaseException as error:
                failure.append(error)
                return False

    samplers: list[Any] = []

    def allocate(info: Any) -> Any:
        sampler = BufferSampler(info)
        samplers.append(sampler)
        return sampler

    si.setStateValidityChecker(is_valid)
    si.setValidStateSamplerAllocator(allocate)
    validator = Validator(si)
    si.setMotionValidator(validator)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    if settings.planner == "prmstar":
        planner = og.PRMstar(si)
    else:
        planner = og.PRM(si)
        planner.setMaxNearestNeighbors(settings.neighbours)
    planner.setProblemDefinition(pdef)
    planner.setup()
    keep.update(validator=validator, pdef=pdef, planner=planner, samplers=samplers)

    bar = Progress(target, "roadmap: sampling", progress, unit="vertex")
    keep["bar"] = bar

    def done() -> bool:
        count = planner.milestoneCount()
        if count & 255 == 0:
            bar.set(count)
        return bool(failure) or count >= target

    ptc = ob.PlannerTerminationCondition(done)
    keep["ptc"] = ptc
    planner.growRoadmapPtc(ptc)
    bar.set(planner.milestoneCount())
    bar.close()
    if failure:
        raise failure[0]
    if planner.milestoneCount() != target:  # pragma: no cover - defensive
        raise MotionError(
            f"OMPL stopped at {planner.milestoneCount()} of {target} roadmap vertices"
        )

    data = ob.PlannerData(si)
    keep["data"] = data
    planner.getPlannerData(data)
    count = data.numVertices()
    coords = np.empty((count, dof))
    for i in range(count):
        state = data.getVertex(i).getState()
        coords[i] = [state[k] for k in range(dof)]
    pairs: list[tuple[int, int]] = []
    for i in range(count):
        pairs.extend((i, j) for j in data.getEdges(i) if i < j)
    return coords, pairs, count


def grow_with_ompl(
    dof: int,
    lower: np.ndarray,
    upper: np.ndarray,
    settings: Settings,
    source: SampleSource,
    inline: Callable[[np.ndarray, np.ndarray], bool] | None,
    progress: bool | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Run OMPL's PRM growth; return vertices in serving order (start first) and edges
    `i < j` in that numbering.

    Every OMPL object is released before returning, on errors too: the objects live in
    `_grow_ompl`'s frame and in `keep`; an exception's traceback would keep that frame (and
    through the sampler, the planner) alive, so its frames' locals are cleared (the line
    information stays) before it propagates.
    """
    from ompl import util as ou

    target = settings.vertices
    failure: list[BaseException] = []
    keep: dict[str, Any] = {}
    previous_level = ou.getLogLevel()
    try:
        coords, pairs, count = _grow_ompl(keep, failure, dof, lower, upper, settings, source,
                                          inline, progress)
    except BaseException as error:
        traceback.clear_frames(error.__traceback__)
        raise
    finally:
        for failed in failure:
            traceback.clear_frames(failed.__traceback__)
        failure.clear()
        bar = keep.get("bar")
        if bar is not None:
            bar.close()
        keep.clear()
        gc.collect()
        ou.setLogLevel(previous_level)

    served = np.asarray(source.served, dtype=float).reshape(-1, dof)
    if len(served) != target or count != target:
        raise MotionError(
            f"internal error: OMPL returned {count} vertices for {len(served)} samples"
        )
    # PlannerData numbers vertices in its own order: map them back to the serving order.
    order = {row.tobytes(): k for k, row in enumerate(served)}
    if len(order) != len(served):  # pragma: no cover - equal random floats
        raise MotionError("internal error: two roadmap samples are identical")
    try:
        index = np.array([order[row.tobytes()] for row in coords], dtype=np.int64)
    except KeyError:  # pragma: no cover - defensive
        raise MotionError("internal error: OMPL returned a state that was never sampled") from None
    edges = index[np.asarray(pairs, dtype=np.int64).reshape(-1, 2)]
    edges = np.sort(edges, axis=1)
    edges = edges[np.lexsort((edges[:, 1], edges[:, 0]))]
    return served, edges


def ompl_version() -> str:
    """The installed OMPL's version, read from its package metadata (importing OMPL takes
    tens of milliseconds, and its module has no `__version__`)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ompl")
    except PackageNotFoundError:  # pragma: no cover - built without package metadata
        return "unknown"


