"""The picture's size, timing and colours."""

from __future__ import annotations

SIZE = (800, 600)  # the picture, caption bar included
FPS = 20
FRAME_STEP = 0.12  # radians of the largest joint move between frames (before max_frames)
MAX_FRAMES = 300  # distinct frames drawn at most (held frames count once)
HOLD = 10  # animation frames the frame at a label change (or of a still step) lasts
START_HOLD = 15
END_HOLD = 40
FOV = 45.0  # vertical field of view, degrees
SIDE_ANGLE = 15.0  # degrees the camera turns sideways from the objects' faces
ELEVATIONS = (35, 45, 55, 70, 85)  # degrees above the horizon, tried in turn
AZIMUTHS = (0, 30, -30, 60, -60, 90, -90, 135, -135, 180)  # degrees turned, tried in turn
MARGIN = 0.04  # of the picture's width and height, on each side, around the framed points

GREY = (0.62, 0.62, 0.65, 1.0)
FLOOR = (0.82, 0.84, 0.80, 1.0)
DOOR = (0.55, 0.35, 0.18, 1.0)
BUTTON = (0.15, 0.35, 0.85, 1.0)
PRESSED = (1.0, 0.85, 0.05, 1.0)
OBJECT = (0.85, 0.85, 0.85, 1.0)
ARM = (0.95, 0.5, 0.1, 1.0)
HAND = (0.85, 0.15, 0.1, 1.0)
AWAY = (0.0, 0.0, -1000.0)  # where hidden bodies go
LIGHT = [-0.4, -0.6, 1.0]

# the annotations (8-bit RGB)
BAR = (34, 38, 46)
BAR_TEXT = (255, 255, 255)
BAR_DIM = (178, 190, 204)
PROGRESS = (255, 217, 13)
TAG = (255, 255, 255)
TAG_LIT = (255, 217, 13)
TAG_GONE = (196, 196, 196)
TAG_REGION = (214, 232, 250)
TAG_TEXT = (20, 20, 24)
TAG_EDGE = (60, 60, 70)

