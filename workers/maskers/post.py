"""Mask post-processing: dilation, robot exclusion, beta exclusion, multi-object strategies.

**beta exclusion** (the paper's incomplete-mask study): a fraction beta of the object's mask
pixels is left unmasked. Scheme ``cut`` (the default) removes a contiguous slab: the mask pixels
are ordered along a direction drawn once per episode from the trial's seed, and the first beta
of them are dropped, like a segmenter that missed one side of the object. Scheme ``random`` drops
beta of the pixels uniformly at random (speckle, mostly undone by inpainting: a weaker test).
Exclusion is applied per object, before dilation, on every frame with the same direction.

**Strategies** for tasks with several objects: ``all`` masks every task object (the paper's best),
``first`` / ``second`` mask only that object, ``first_then_second`` masks the first until the
gripper closes on something, then the second; ``subtask`` masks the current sub-task's objects,
advancing after each grasp-then-release.
"""

from __future__ import annotations

import cv2
import numpy as np

STRATEGIES = ("all", "first", "second", "first_then_second", "subtask")
BETA_SCHEMES = ("cut", "random")
GRIPPER_CLOSED_BELOW = 0.07  # metres of finger opening (proprio[3]); fully open is 0.08


def gripper_closed(proprio) -> bool:
    """Whether the gripper is closed, from the robot's own state (finger opening, proprio[3])."""
    return float(proprio[3]) < GRIPPER_CLOSED_BELOW


def dilate(mask: np.ndarray, pixels: int) -> np.ndarray:
    if pixels <= 0:
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * pixels + 1, 2 * pixels + 1))
    return cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)


def exclude_fraction(mask: np.ndarray, beta: float, scheme: str, direction: float, rng) -> np.ndarray:
    if beta <= 0 or not mask.any():
        return mask
    ys, xs = np.nonzero(mask)
    n_drop = int(round(beta * len(xs)))
    if scheme == "cut":
        order = np.argsort(xs * np.cos(direction) + ys * np.sin(direction), kind="stable")
    else:
        order = rng.permutation(len(xs))
    out = mask.copy()
    out[ys[order[:n_drop]], xs[order[:n_drop]]] = False
    return out


class StrategyState:
    """Which nouns to mask now, from the strategy and the gripper's history."""

    def __init__(self, strategy: str, nouns: tuple[str, ...], subtasks: tuple[tuple[str, ...], ...] = ()):
        if strategy not in STRATEGIES:
            raise ValueError(f"unknown strategy {strategy!r} (choices: {', '.join(STRATEGIES)})")
        if strategy in ("second", "first_then_second") and len(nouns) < 2:
            raise ValueError(f"strategy {strategy!r} needs a task with two objects, got {nouns}")
        self.strategy, self.nouns = strategy, tuple(nouns)
        self.subtasks = subtasks or (self.nouns,)
        self.grasped_once, self.closed, self.stage = False, False, 0

    def update(self, gripper_width: float) -> None:
        closed = gripper_width < GRIPPER_CLOSED_BELOW  # as gripper_closed(proprio)
        if self.closed and not closed:  # a release
            self.stage = min(self.stage + 1, len(self.subtasks) - 1)
        self.grasped_once |= closed
        self.closed = closed

    def active(self) -> tuple[str, ...]:
        s = self.strategy
        if s == "all":
            return self.nouns
        if s == "first":
            return self.nouns[:1]
        if s == "second":
            return self.nouns[1:2]
        if s == "first_then_second":
            return self.nouns[1:2] if self.grasped_once else self.nouns[:1]
        return tuple(n for n in self.subtasks[self.stage] if n in self.nouns)


def shift_mask(mask: np.ndarray, offset: tuple[int, int]) -> np.ndarray:
    """``mask`` moved by (dy, dx) pixels; what leaves the frame is dropped, what enters is False."""
    dy, dx = offset
    h, w = mask.shape
    out = np.zeros_like(mask)
    ys, yd = (slice(0, h - dy), slice(dy, h)) if dy >= 0 else (slice(-dy, h), slice(0, h + dy))
    xs, xd = (slice(0, w - dx), slice(dx, w)) if dx >= 0 else (slice(-dx, w), slice(0, w + dx))
    out[yd, xd] = mask[ys, xs]
    return out


def placebo_offset(mask: np.ndarray, forbidden: np.ndarray, rng, tries: int = 500) -> tuple[int, int] | None:
    """A seeded (dy, dx) that moves the whole of ``mask`` inside the frame onto pixels that are not
    ``forbidden`` (the task objects and the robot); None when no such place is found in ``tries``."""
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return None
    h, w = mask.shape
    lo_y, hi_y, lo_x, hi_x = -ys.min(), h - 1 - ys.max(), -xs.min(), w - 1 - xs.max()
    for _ in range(tries):
        dy, dx = int(rng.integers(lo_y, hi_y + 1)), int(rng.integers(lo_x, hi_x + 1))
        if (dy, dx) != (0, 0) and not forbidden[ys + dy, xs + dx].any():
            return dy, dx
    return None
