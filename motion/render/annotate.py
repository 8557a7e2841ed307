"""What a frame explains: the caption bar and the name tags, laid out without overlaps."""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from motion.render.framing import Camera, box_bounds, box_corners
from motion.render.style import (
    BAR,
    BAR_DIM,
    BAR_TEXT,
    PROGRESS,
    TAG,
    TAG_EDGE,
    TAG_GONE,
    TAG_LIT,
    TAG_REGION,
    TAG_TEXT,
)
from motion.world import Shape, World
from sitcalc.frozen import frozen


@functools.lru_cache(maxsize=16)
def tag_font(px: int) -> Any:
    """Pillow's bundled scalable font at `px` pixels (no system fonts needed); its bitmap
    font on a Pillow older than 10.1."""
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=px)
    except (TypeError, OSError, AttributeError):  # pragma: no cover - Pillow < 10.1
        return ImageFont.load_default()


def _text_size(font: Any, text: str) -> tuple[int, int, int, int]:
    """(left, top, width, height) of the ink box of `text` drawn at (0, 0)."""
    left, top, right, bottom = font.getbbox(text)
    return int(left), int(top), int(math.ceil(right - left)), int(math.ceil(bottom - top))


def tag_image(text: str, font: Any, background: tuple[int, int, int], edge: bool) -> np.ndarray:
    from PIL import Image, ImageDraw

    left, top, w, h = _text_size(font, text)
    ascent = _text_size(font, "Ag")
    pad = max(2, h // 5)
    height = ascent[3] + 2 * pad
    image = Image.new("RGB", (w + 2 * pad + 2, height + 2), background)
    draw = ImageDraw.Draw(image)
    if edge:
        draw.rectangle([0, 0, image.width - 1, image.height - 1], outline=TAG_EDGE)
    draw.text((1 + pad - left, 1 + pad - ascent[1]), text, font=font, fill=TAG_TEXT)
    return np.asarray(image, dtype=np.uint8).copy()


@frozen
class Tag:
    """A name tag: its anchor box in the picture and its drawings per state."""

    name: str
    kind: str  # "object" | "obstacle" | "region"
    anchor: tuple[float, float, float, float]  # x0, y0, x1, y1 of the thing's projection
    images: tuple[tuple[str, np.ndarray], ...]  # state -> RGB image

    def image(self, state: str) -> np.ndarray:
        for key, value in self.images:
            if key == state:
                return value
        return self.images[0][1]


def _projected_box(cam: Camera, box: np.ndarray) -> tuple[float, float, float, float] | None:
    pixels, front = cam.project(box_corners(box))
    if not front.all():
        return None
    x0, y0 = pixels.min(axis=0)
    x1, y1 = pixels.max(axis=0)
    width, height = cam.size
    if x1 < 0 or y1 < 0 or x0 > width or y0 > height:
        return None
    return float(x0), float(y0), float(x1), float(y1)


def make_tags(
    world: World,
    cam: Camera,
    bounds: np.ndarray,
    px: int,
    seen: dict[str, tuple[float, float, float, float]],
) -> list[Tag]:
    """The name tags of the objects, the movable obstacles and the `hand_in` regions; a
    thing's tag goes by the part of it the picture shows (`seen`: name -> pixel box), by
    its whole projection when hidden."""
    font = tag_font(px)
    tags: list[Tag] = []
    for obj in world.objects:
        box = box_bounds(Shape("box", size=obj.size), obj.pose.xyz, obj.pose.rpy)
        anchor = seen.get(obj.name) or _projected_box(cam, box)
        if anchor is not None:
            images = (
                ("plain", tag_image(obj.name, font, TAG, True)),
                ("lit", tag_image(obj.name, font, TAG_LIT, True)),
            )
            tags.append(Tag(obj.name, "object", anchor, images))
    for obstacle in world.movable_obstacles:
        box = box_bounds(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy)
        anchor = seen.get(obstacle.name) or _projected_box(cam, box)
        if anchor is not None:
            images = (
                ("plain", tag_image(obstacle.name, font, TAG, True)),
                ("gone", tag_image(f"{obstacle.name} (absent)", font, TAG_GONE, True)),
            )
            tags.append(Tag(obstacle.name, "obstacle", anchor, images))
    for label in world.labels:
        if label.kind != "hand_in":
            continue
        lo = np.maximum(np.asarray(label.region_min, dtype=float), bounds[0])
        hi = np.minimum(np.asarray(label.region_max, dtype=float), bounds[1])
        if np.any(hi < lo):
            continue
        centre = (lo + hi) / 2
        pixels, front = cam.project(centre[None, :])
        if not front[0]:
            continue
        x, y = pixels[0]
        images = (
            ("plain", tag_image(label.atom, font, TAG_REGION, False)),
            ("lit", tag_image(label.atom, font, TAG_LIT, False)),
        )
        tags.append(Tag(label.atom, "region", (x, y, x, y), images))
    return tags


def _overlap(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> int:
    """Pixels two boxes (x0, y0, x1, y1) share."""
    return max(0, min(a[2], b[2]) - max(a[0], b[0])) * max(0, min(a[3], b[3]) - max(a[1], b[1]))


def layout_tags(tags: list[Tag], size: tuple[int, int]) -> list[tuple[int, int]]:
    """Top-left corners of the tags, placed one by one: below their thing, above, right,
    left, or a tag's height further below or above, whichever covers the fewest pixels of
    the tags placed before (first) and of the other things (second), preferring that
    order; inside the picture when it fits."""
    width, height = size
    things = [
        (
            int(t.anchor[0]),
            int(t.anchor[1]),
            int(math.ceil(t.anchor[2])),
            int(math.ceil(t.anchor[3])),
        )
        for t in tags
    ]
    placed: list[tuple[int, int, int, int]] = []
    corners = []
    for index, tag in enumerate(tags):
        h = max(img.shape[0] for _s, img in tag.images)
        w = max(img.shape[1] for _s, img in tag.images)
        x0, y0, x1, y1 = tag.anchor
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        gap = 2
        if tag.kind != "object":  # at the middle of a region or of a door's visible part
            options = [(cx - w / 2, cy - h / 2), (cx - w / 2, cy + gap), (cx - w / 2, cy - h - gap)]
        else:
            options = [
                (cx - w / 2, y1 + gap),
                (cx - w / 2, y0 - h - gap),
                (x1 + gap, cy - h / 2),
                (x0 - w - gap, cy - h / 2),
                (cx - w / 2, y1 + h + 2 * gap),
                (cx - w / 2, y0 - 2 * h - 2 * gap),
            ]
        best: tuple[tuple[int, int, int], tuple[int, int, int, int]] | None = None
        for rank, (ox, oy) in enumerate(options):
            x = min(max(int(round(ox)), 0), max(width - w, 0))
            y = min(max(int(round(oy)), 0), max(height - h, 0))
            box = (x, y, x + w, y + h)
            cost = (
                sum(_overlap(box, other) for other in placed),
                sum(_overlap(box, thing) for k, thing in enumerate(things) if k != index),
                rank,
            )
            if best is None or cost < best[0]:
                best = (cost, box)
        assert best is not None
        placed.append(best[1])
        corners.append((best[1][0], best[1][1]))
    return corners


def paste_image(canvas: np.ndarray, image: np.ndarray, x: int, y: int) -> None:
    h, w = image.shape[:2]
    height, width = canvas.shape[:2]
    x0, y0 = max(x, 0), max(y, 0)
    x1, y1 = min(x + w, width), min(y + h, height)
    if x1 > x0 and y1 > y0:
        canvas[y0:y1, x0:x1] = image[y0 - y : y1 - y, x0 - x : x1 - x]


def caption_bar(
    width: int, height: int, line1: str, line2: str, right: str, progress: float, px: int
) -> np.ndarray:
    """The caption bar: `line1` (bold white), `line2` (dim), `right` at the top right, and a
    progress bar along the bottom edge (`progress` in [0, 1])."""
    from PIL import Image, ImageDraw

    image = Image.new("RGB", (width, height), BAR)
    draw = ImageDraw.Draw(image)
    big, small = tag_font(px), tag_font(max(8, px - 3))
    pad = max(3, px // 3)
    draw.text((pad, pad), line1, font=big, fill=BAR_TEXT, stroke_width=0)
    if right:
        w = _text_size(small, right)[2]
        draw.text((width - pad - w, pad + 2), right, font=small, fill=BAR_DIM)
    if line2:
        draw.text((pad, pad + px + max(2, px // 4)), line2, font=small, fill=BAR_DIM)
    thick = max(2, height // 16)
    if progress > 0:
        draw.rectangle(
            [0, height - thick, int(round(progress * width)) - 1, height - 1], fill=PROGRESS
        )
    return np.asarray(image, dtype=np.uint8).copy()


def layout_sizes(size: tuple[int, int], annotate: bool) -> tuple[int, int, int]:
    """(caption bar height, caption font px, tag font px) for pictures of `size`."""
    width, height = size
    if not annotate:
        return 0, 0, 0
    px = max(9, min(round(height / 28), round(width / 36)))
    bar = min(2 * px + 3 * max(2, px // 4) + max(3, px // 3) + 2, height // 3)
    tag_px = max(8, min(round(height / 46), round(width / 60)))
    return bar, px, tag_px


