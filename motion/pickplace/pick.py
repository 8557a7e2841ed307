"""Pick and place end to end: a theory with `at(O,P)` / `holding(O)`, a world with movable
objects, the layered roadmap, the combined solve, decoding and the exact replay (docs/pick.md).

    problem = load_pick_problem("examples/kitchen/kitchen.sc", "examples/kitchen/world.toml")
    result = plan(problem)                   # motion.planning.cpmp.CpmpResult, fewest actions first
    decoded = decode(problem, result)        # a Trajectory and the layer of each situation
    report = validate(problem, decoded)      # replayed in pybullet, held objects included

The stages are those of `motion.planning.cpmp` (docs/cpmp.md) with the roadmap replaced by the
layers of `motion.pickplace.layers`: their regions (prefixed by the layer: `r3` is the free layer's,
`h1_r3` the first held layer's) and the grasp/release transitions between them are the motion
facts; `encodings/pick.lp` combines them with the theory and ties the theory's `at(O,P)` to
those transitions.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import sitcalc
from motion.errors import MotionError
from motion.extraction import facts as F
from motion.pickplace.decode import Decoded, decode
from motion.pickplace.problem import (
    DEFAULT_RESOLUTION,
    PickProblem,
    build_pick_layers,
    check_theory,
    layer_facts,
    layer_stats,
    load_pick_problem,
    pick_facts,
    pick_program,
    read_pick_world,
)
from motion.pickplace.replay import PickReport, validate
from motion.planning.cpmp import CpmpResult, Diagnostics, decode_motion, resolve_goal
from sitcalc.compile.program import Program
from sitcalc.solving.result import Status
from sitcalc.timers import timing

__all__ = ["DEFAULT_RESOLUTION", "Decoded", "PickProblem", "PickReport", "build_pick_layers",
           "check_theory", "decode", "layer_facts", "layer_stats",
           "load_pick_problem", "pick_facts", "pick_program", "plan", "read_pick_world",
           "render_gif", "validate"]


# --------------------------------------------------------------------------- solving


def plan(problem: PickProblem, goal: Any = None, *,
         on_stage: Callable[[str], None] | None = None, **solve_options: Any) -> CpmpResult:
    """A shortest plan of the theory the robot can realize, objects moved by pick and place.
    `solve_options` are those of `sitcalc.solve_program`."""
    from sitcalc.solving.solver import goal_formula

    seconds: list[tuple[str, float]] = []
    with timing("compile", seconds):
        formula = resolve_goal(problem.theory, goal)
        program = pick_program(problem, formula)
    if on_stage:
        on_stage("solving")
    with timing("solve", seconds):
        result = sitcalc.solve_program(program, theory=problem.theory,
                                       goal=goal_formula(problem.theory, formula),
                                       keep_atoms=F.DECODE_ATOMS, **solve_options)
    start = problem.abstraction.start  # the class of the start region
    if result.status is not Status.PLAN_FOUND or result.plan is None:
        diagnostics = Diagnostics()
        if result.status is not Status.TIMEOUT:
            with timing("logic_only", seconds):
                diagnostics = _explain(problem, program, formula, solve_options)
        return CpmpResult(result.status, None, result, start, diagnostics=diagnostics,
                          seconds=tuple(seconds))
    with timing("decode_regions", seconds):
        steps, present, valuations = decode_motion(result.atoms[0], result.plan, start)
    return CpmpResult(result.status, result.plan, result, start, steps, present, valuations,
                      seconds=tuple(seconds))


def _explain(problem: PickProblem, program: Program, formula: Any,
             options: dict[str, Any]) -> Diagnostics:
    """No plan with motion: the theory alone is solved; when it has a plan, the first step of
    it the robot cannot realize is named (the plan fixed, grounded step by step)."""
    from motion.planning.cpmp import fix_plan
    from sitcalc.solving.solver import Session

    keep = {k: v for k, v in options.items()
            if k in ("max_horizon", "min_horizon", "timeout", "clingo_args", "threads")}
    logic = sitcalc.solve(problem.theory, formula, **keep)
    if logic.status is not Status.PLAN_FOUND or logic.plan is None:
        return Diagnostics(logic_status=logic.status.value,
                           message=f"the theory alone has no plan either ({logic.status.value})")
    session = Session(fix_plan(program, logic.plan))
    session.ground([("base", [])])
    blocked = None
    for t in range(1, len(logic.plan) + 1):
        session.ground([("step", [t])])
        if session.solve(models=1, keep=()).result == "UNSAT":
            blocked = t
            break
    message = (f"the theory alone has a plan of {len(logic.plan)} actions; the motion side "
               "blocks it")
    action = None
    if blocked is not None:
        action = logic.plan[blocked - 1]
        message += f": step {blocked}, {action}, cannot be realized by the robot"
    return Diagnostics(logic_status=logic.status.value, logic_plan=tuple(logic.plan),
                       blocked_step=blocked, blocked_action=action, message=message)


# --------------------------------------------------------------------------- rendering


def render_gif(problem: PickProblem, decoded: Decoded, path: str | Path, *,
               size: tuple[int, int] = (640, 480), max_frames: int = 200) -> Path:
    """A GIF of the trajectory (`motion.render`'s frames, caption bar and camera): each frame
    drawn in its situation's layer, so the held object travels in the hand as a link of the
    robot there; the resting objects where the theory puts them, each in its colour."""
    from PIL import Image

    from motion.render import FPS, fit_camera, frame_plan, step_caption
    from motion.render.annotate import caption_bar, layout_sizes
    from motion.render.scene import Scene

    traj = decoded.trajectory
    plan_frames = frame_plan(traj, max_frames)
    bar, px, _tag = layout_sizes(size, True)
    view_size = (size[0], size[1] - bar)
    cam = fit_camera(problem.world, view_size, plan_frames.qs)
    n = len(traj.plan)
    scenes: dict[int, Any] = {}
    images = []
    try:
        for f in range(len(plan_frames)):
            s = int(plan_frames.situation[f])
            layer = decoded.layers[s]
            if layer not in scenes:
                scenes[layer] = _colour(problem, layer, Scene(
                    problem.layered.layers[layer].layer.world))
            scene = scenes[layer]
            scene.pose(plan_frames.qs[f], decoded.present[s])
            view = scene.image(view_size, cam.view, cam.projection)
            step = int(plan_frames.step[f])
            held = problem.layered.layers[layer].layer.label
            caption = caption_bar(size[0], bar, step_caption(traj, step),
                                   f"holds: {held}" if held else "the hand is empty",
                                   problem.pick.world.name, min(max(step, 0), n) / max(n, 1),
                                   px)
            images.append(Image.fromarray(np.concatenate([caption, view], axis=0)))
    finally:
        for scene in scenes.values():
            scene.close()
    target = Path(path)
    durations = [max(int(round(1000 / FPS * h)), 20) for h in plan_frames.hold.tolist()]
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        images[0].save(target, save_all=True, append_images=images[1:], duration=durations,
                       loop=0)
    except OSError as exc:
        raise MotionError(f"cannot write {str(target)!r}: {exc.strerror or exc}") from None
    return target


def _colour(problem: PickProblem, layer: int, scene: Any) -> Any:
    """Each object in its own colour, resting or held."""
    pick = problem.pick
    colours = {pick.obstacle_name(m, p): m.color for m in pick.movables for p in pick.poses}
    for name, (body, _obstacle) in scene.movable.items():
        if name in colours:
            scene.p.changeVisualShape(body, -1, rgbaColor=colours[name],
                                      physicsClientId=scene.client)
    held = problem.layered.layers[layer].layer
    if held.object is not None and held.held_link is not None:
        link = scene.kin.model.links.index(held.held_link)
        scene.p.changeVisualShape(scene.robot, link, rgbaColor=pick.movable(held.object).color,
                                  physicsClientId=scene.client)
    return scene
