"""First-frame annotators: where is each named object? (Track2Mask's prompt for the tracker.)

Each annotator returns, per noun, an ``Annotation`` (a box, points, and/or a mask) or nothing
when it cannot find the object (the episode then runs as the base policy, flagged).

| name | source | what it gives |
| --- | --- | --- |
| gt | the simulator's segmentation (oracle) | the exact mask |
| placebo | the control: the GT mask, moved by Track2Mask to a seeded place off the objects and robot | the exact mask |
| point | k random points inside the GT mask (the reference: k = 5), or user-given points | points |
| box | the GT mask's bounding box, or a user-given box | box |
| color_detector | weight-free: colour word + shape word of the noun, HSV ranges, connected components | box + mask |
| grounding_dino | transformers' Grounding DINO from a user's local weights (box 0.25, text 0.3) | box |
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from workers.maskers.grounding_dino import GroundingDinoDetector
from workers.registry import Registry
from workers.simulators.base import Observation


@dataclass(frozen=True)
class Annotation:
    box: tuple[int, int, int, int] | None = None  # x0, y0, x1, y1 (inclusive pixels)
    points: np.ndarray | None = None  # [k, 2] (x, y)
    mask: np.ndarray | None = None  # bool [H, W]


ANNOTATORS: Registry = Registry("annotator")


def gt_mask(obs: Observation, camera: str, noun: str) -> np.ndarray:
    return np.isin(obs.segmentation[camera], obs.object_ids[noun])


def mask_box(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return None
    return int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())


@ANNOTATORS.register("gt")
def annotate_gt(obs: Observation, camera: str, nouns, rng, **_) -> dict[str, Annotation | None]:
    out = {}
    for noun in nouns:
        m = gt_mask(obs, camera, noun)
        out[noun] = Annotation(box=mask_box(m), mask=m) if m.any() else None
    return out


@ANNOTATORS.register("placebo")
def annotate_placebo(obs: Observation, camera: str, nouns, rng, **kwargs) -> dict[str, Annotation | None]:
    """The masking control. It annotates like ``gt`` (the tracker follows the real objects); Track2Mask
    then moves the mask, same area and shape, to a place that overlaps neither the task objects nor
    the robot (fixed per episode by the trial's seed) and inpaints there instead."""
    return annotate_gt(obs, camera, nouns, rng, **kwargs)


@ANNOTATORS.register("point")
def annotate_points(obs: Observation, camera: str, nouns, rng, k: int = 5, points: dict | None = None, **_):
    out = {}
    for noun in nouns:
        if points and noun in points:
            out[noun] = Annotation(points=np.asarray(points[noun], dtype=float).reshape(-1, 2))
            continue
        ys, xs = np.nonzero(gt_mask(obs, camera, noun))
        if len(xs) == 0:
            out[noun] = None
            continue
        pick = rng.choice(len(xs), size=min(k, len(xs)), replace=False)
        out[noun] = Annotation(points=np.stack([xs[pick], ys[pick]], axis=1).astype(float))
    return out


@ANNOTATORS.register("box")
def annotate_boxes(obs: Observation, camera: str, nouns, rng, boxes: dict | None = None, **_):
    out = {}
    for noun in nouns:
        if boxes and noun in boxes:
            out[noun] = Annotation(box=tuple(int(v) for v in boxes[noun]))
            continue
        box = mask_box(gt_mask(obs, camera, noun))
        out[noun] = Annotation(box=box) if box else None
    return out


# Hue ranges in OpenCV's 0-179 scale, with minimum saturation / value; None hue = achromatic.
COLOR_WORDS = {
    "red": [((0, 8), 120, 60), ((170, 179), 120, 60)],
    "orange": [((9, 20), 120, 80)],
    "yellow": [((21, 34), 120, 80)],
    "green": [((35, 85), 100, 50)],
    "blue": [((95, 130), 120, 50)],
    "purple": [((131, 160), 80, 50)],
    "brown": [((5, 25), 80, 40)],
}
SHAPE_AREA = {"cube": (15, 900), "block": (15, 900), "plate": (80, 4000), "bin": (150, 6000), "bowl": (80, 4000)}


def color_mask(image: np.ndarray, color: str) -> np.ndarray:
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
    if color == "white":
        return (hsv[..., 1] < 40) & (hsv[..., 2] > 200)
    mask = np.zeros(image.shape[:2], bool)
    for (h0, h1), s_min, v_min in COLOR_WORDS[color]:
        mask |= (hsv[..., 0] >= h0) & (hsv[..., 0] <= h1) & (hsv[..., 1] >= s_min) & (hsv[..., 2] >= v_min)
    if color == "brown":  # dark orange: exclude the bright, saturated oranges
        mask &= hsv[..., 2] < 170
    return mask


@ANNOTATORS.register("color_detector")
def annotate_color(obs: Observation, camera: str, nouns, rng, **_):
    """Finds "<colour> <shape>" nouns: the largest blob of that colour whose area fits the shape."""
    image = obs.images[camera]
    out = {}
    for noun in nouns:
        words = noun.lower().split()
        color = next((w for w in words if w in COLOR_WORDS or w == "white"), None)
        shape = next((w for w in words if w in SHAPE_AREA), None)
        if color is None:
            out[noun] = None
            continue
        lo, hi = SHAPE_AREA.get(shape, (10, 10_000))
        m = cv2.morphologyEx(color_mask(image, color).astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        n, labels, stats, _ = cv2.connectedComponentsWithStats(m)
        best = [i for i in range(1, n) if lo <= stats[i, cv2.CC_STAT_AREA] <= hi]
        if not best:
            out[noun] = None
            continue
        i = max(best, key=lambda j: stats[j, cv2.CC_STAT_AREA])
        blob = labels == i
        out[noun] = Annotation(box=mask_box(blob), mask=blob)
    return out


_DETECTORS: dict = {}  # path -> GroundingDinoDetector: loaded once per process, not per episode


@ANNOTATORS.register("grounding_dino", weights="grounding_dino_path")  # model weights: heavy
def annotate_grounding_dino(obs: Observation, camera: str, nouns, rng, grounding_dino_path: str | None = None,
                            box_threshold: float = 0.25, text_threshold: float = 0.3, **_):
    """A user's local Grounding DINO (workers/maskers/grounding_dino.py)."""

    key = (grounding_dino_path, box_threshold, text_threshold)
    if key not in _DETECTORS:
        _DETECTORS[key] = GroundingDinoDetector(grounding_dino_path, box_threshold, text_threshold)
    boxes = _DETECTORS[key].detect(obs.images[camera], list(nouns))
    return {noun: (Annotation(box=boxes[noun]) if boxes.get(noun) else None) for noun in nouns}
