"""Pictures of a plan: a GIF (or PNG frames) from pybullet's headless TinyRenderer, or
pybullet's GUI window.

`render_gif(traj, world, path)` draws the world in a private pybullet client (DIRECT mode,
`ER_TINY_RENDERER`, no display needed): static obstacles in grey, movable-state obstacles
(doors) in brown while their `present_while` formula holds in the robot's current situation
(they vanish once open), objects as boxes (labeled buttons in blue, turning yellow while the
hand touches them, i.e. while their label holds; unlabeled objects in light grey) and the arm
in orange with a red hand, moving along the trajectory.

What a frame explains (`annotate=True`, the default):

* a caption bar above the scene: the plan step and its action (`step 5/17  push(unlock)`,
  `start` before the first action), the shared atoms true at the frame (`touching(unlock)`),
  the world's name and a progress bar over the steps;
* a name tag on every object, every movable obstacle (`d1`, `d1 (absent)` once it is gone)
  and every `hand_in` region (at the middle of its box, clipped to the framed space); a tag
  turns yellow while its label holds.

Frames (`frame_plan`): one at the start, then along every segment of the path
`ceil(move / FRAME_STEP)` of them (`move` the segment's largest joint move; at least one per
segment that moves), the step size growing until at most `max_frames` distinct frames are
drawn. The frame at each label change (the end of a step's transition, where a touch begins
or ends) is held for `HOLD` frames of the animation, so every touch is seen; a step that does
not move the robot (opening a door by a theory action alone) gets a held frame of its own;
the start is held `START_HOLD` frames, the end `END_HOLD`. A held frame is drawn once: in a
GIF it is one image with a longer duration.

The camera looks from the side the objects' touchable faces look to (turned 15 degrees sideways,
so that the arm hides less of what it touches), 35 degrees above the horizon or higher until no
static obstacle hides the shoulder or the hand along the plan, and is fitted to the robot's
reach along the plan (its links at every frame), the objects and the movable obstacles:
they fill the picture up to a margin. Static obstacles (floors, walls) are drawn but not
framed.

Speed: the static scene (everything but the arm) is drawn once per set of present obstacles,
with the buttons plain and lit (a lit button's pixels are taken from the lit drawing); each
frame draws the arm alone, in the window of the picture its links' bounding boxes project
to, and puts its pixels in front of the scene's by their depth. Without shadows this is the
picture a full drawing gives. Captions and tags are drawn once per text and pasted; the GIF
is quantized to one palette.

Situations: the plan is executed with the theory (`theory=` or, when the trajectory names a
readable theory file, that file); without a theory every obstacle is drawn all the time.

`show_gui(traj, world)` plays the same scene in pybullet's GUI where a display exists.

The package: `plan` (which frames, captions, situations), `framing` (the camera), `scene`
(the pybullet bodies), `annotate` (caption bar and tags), `painter` (the frames), `output`
(GIF, PNG frames, the GUI window), `style` (size, timing, colours).
"""

from motion.render.framing import (
    Camera,
    camera,
    fit_camera,
    framed_points,
    scene_bounds,
)
from motion.render.output import (
    has_display,
    render_gif,
    show_gui,
)
from motion.render.painter import (
    render_frames,
)
from motion.render.plan import (
    FramePlan,
    frame_plan,
    present_obstacles,
    step_caption,
    waypoint_situations,
)
from motion.render.style import (
    END_HOLD,
    FPS,
    FRAME_STEP,
    HOLD,
    MARGIN,
    MAX_FRAMES,
    SIZE,
    START_HOLD,
    TAG,
    TAG_GONE,
    TAG_LIT,
    TAG_REGION,
)

__all__ = [
    "Camera",
    "END_HOLD",
    "FPS",
    "FRAME_STEP",
    "FramePlan",
    "HOLD",
    "MARGIN",
    "MAX_FRAMES",
    "SIZE",
    "START_HOLD",
    "TAG",
    "TAG_GONE",
    "TAG_LIT",
    "TAG_REGION",
    "camera",
    "fit_camera",
    "frame_plan",
    "framed_points",
    "has_display",
    "present_obstacles",
    "render_frames",
    "render_gif",
    "scene_bounds",
    "show_gui",
    "step_caption",
    "waypoint_situations",
]
