"""Trackers: from the first-frame annotation, a mask of every object on every frame.

- ``gt``: the simulator's segmentation (the oracle), exact masks every frame.
- ``opencv``: no model files. grabCut on frame 0 from the box / points, then on each frame an
  HSV-histogram back-projection, searched around the last position (meanShift), thresholded.
- ``sam2``: a user's SAM2 checkpoint (random weights in tests): SAM2's video predictor, streaming
  one frame per step (sam2_stream.py).

Contract: ``reset(first_obs, camera, annotations)``, then ``track(obs) -> {noun: bool mask}``.
"""

from __future__ import annotations

import contextlib

import cv2
import numpy as np

from workers.maskers.annotators import Annotation, gt_mask
from workers.registry import Registry
from workers.simulators.base import Observation

TRACKERS: Registry = Registry("tracker")


@TRACKERS.register("gt")
class GTTracker:
    def reset(self, first_obs: Observation, camera: str, annotations: dict[str, Annotation]) -> None:
        self.camera, self.nouns = camera, list(annotations)

    def track(self, obs: Observation) -> dict[str, np.ndarray]:
        return {noun: gt_mask(obs, self.camera, noun) for noun in self.nouns}


def initial_mask(image: np.ndarray, ann: Annotation, iters: int = 3) -> np.ndarray:
    """An object mask from an annotation: the given mask, or grabCut seeded by the box / points."""
    if ann.mask is not None:
        return ann.mask.astype(bool)
    h, w = image.shape[:2]
    if ann.box is not None:
        x0, y0, x1, y1 = ann.box
    else:
        pts = np.asarray(ann.points)
        spread = max(4.0, float(np.ptp(pts, axis=0).max()) if len(pts) > 1 else 4.0)
        (cx, cy), r = pts.mean(axis=0), int(spread) + 3
        x0, y0, x1, y1 = int(cx) - r, int(cy) - r, int(cx) + r, int(cy) + r
    x0, y0, x1, y1 = max(0, x0 - 1), max(0, y0 - 1), min(w - 1, x1 + 1), min(h - 1, y1 + 1)
    gc = np.full((h, w), cv2.GC_BGD, np.uint8)
    gc[y0:y1 + 1, x0:x1 + 1] = cv2.GC_PR_FGD
    if ann.points is not None:
        for x, y in np.asarray(ann.points).astype(int):
            gc[np.clip(y, 0, h - 1), np.clip(x, 0, w - 1)] = cv2.GC_FGD
    bgd, fgd = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    with contextlib.suppress(cv2.error):  # a degenerate box (all fore- or background) keeps the box
        cv2.grabCut(image[..., ::-1].copy(), gc, None, bgd, fgd, iters, cv2.GC_INIT_WITH_MASK)
    mask = (gc == cv2.GC_FGD) | (gc == cv2.GC_PR_FGD)
    if not mask.any():
        mask[y0:y1 + 1, x0:x1 + 1] = True
    return mask


@TRACKERS.register("opencv")
class ColorTracker:
    """Weight-free: a hue-saturation histogram of the object from frame 0, back-projected on each
    frame, meanShift from the last window (grown by ``search`` px), thresholded inside it."""

    def __init__(self, search: int = 12, threshold: float = 0.25):
        self.search, self.threshold = search, threshold

    def reset(self, first_obs: Observation, camera: str, annotations: dict[str, Annotation]) -> None:
        self.camera = camera
        image = first_obs.images[camera]
        hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
        self.state = {}
        for noun, ann in annotations.items():
            mask = initial_mask(image, ann)
            # A ratio histogram, P(object | colour): colours that are everywhere (table, background)
            # score low even if a few of them slipped into the object's mask.
            obj = cv2.calcHist([hsv], [0, 1], mask.astype(np.uint8), [30, 32], [0, 180, 0, 256])
            everything = cv2.calcHist([hsv], [0, 1], None, [30, 32], [0, 180, 0, 256])
            hist = (255 * np.clip(obj / np.maximum(everything, 1), 0, 1)).astype(np.float32)
            ys, xs = np.nonzero(mask)
            window = (int(xs.min()), int(ys.min()), int(np.ptp(xs)) + 1, int(np.ptp(ys)) + 1)
            self.state[noun] = {"hist": hist, "window": window, "first": mask}
        self._first = True

    def track(self, obs: Observation) -> dict[str, np.ndarray]:
        if self._first:  # frame 0: the annotation's own mask
            self._first = False
            return {noun: s["first"] for noun, s in self.state.items()}
        hsv = cv2.cvtColor(obs.images[self.camera], cv2.COLOR_RGB2HSV)
        h, w = hsv.shape[:2]
        out = {}
        for noun, s in self.state.items():
            prob = cv2.calcBackProject([hsv], [0, 1], s["hist"], [0, 180, 0, 256], 1)
            x, y, bw, bh = s["window"]
            _, window = cv2.meanShift(prob, (x, y, bw, bh), (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 10, 1))
            x, y, bw, bh = window
            roi = np.zeros((h, w), bool)
            roi[max(0, y - self.search):y + bh + self.search, max(0, x - self.search):x + bw + self.search] = True
            mask = roi & (prob > 255 * self.threshold)
            if mask.any():
                ys, xs = np.nonzero(mask)
                s["window"] = (int(xs.min()), int(ys.min()), int(np.ptp(xs)) + 1, int(np.ptp(ys)) + 1)
            out[noun] = mask
        return out


@TRACKERS.register("sam2", weights="checkpoint")  # model weights: heavy
def build_sam2_tracker(checkpoint: str | None = None, config: str = "configs/sam2.1/sam2.1_hiera_t.yaml",
                       image_size: int = 512, allow_random_weights: bool = False, **_):
    from workers.maskers.sam2_stream import SAM2StreamTracker  # lazy: it imports SAM2's torch

    return SAM2StreamTracker(checkpoint=checkpoint, config=config, image_size=image_size,
                             allow_random_weights=allow_random_weights)
