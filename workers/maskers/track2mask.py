"""Track2Mask: objects from the instruction -> first-frame annotation -> tracking -> post-processing
-> inpainting, one registered unit per stage, composed by config.

    masker = Track2Mask(Track2MaskConfig(annotator="box", tracker="opencv", inpainter="telea"))
    masker.reset(first_obs, "put the red cube on the white plate", ("red cube", "white plate"))
    result = masker.mask(obs)      # MaskResult(masked, masks, ok, timings)

Failure handling: an object the annotator cannot find on frame 0 is dropped from the track; if
none is found, every step reports ``ok=False`` (PCD then uses the base action) and the episode
carries on (counted, never a crash). An empty mask on a later frame is flagged the same way.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from workers.maskers.annotators import ANNOTATORS
from workers.maskers.base import MASKERS, MaskResult
from workers.maskers.inpainters import INPAINTERS
from workers.maskers.post import BETA_SCHEMES, StrategyState, dilate, exclude_fraction, placebo_offset, shift_mask
from workers.maskers.trackers import TRACKERS
from workers.simulators.base import Observation


@dataclass(frozen=True)
class Track2MaskConfig:
    """``annotator_options`` / ``tracker_options`` / ``inpainter_options`` go to that stage's
    factory (e.g. ``tracker_options={"checkpoint": "/models/sam2.1_hiera_tiny.pt"}``)."""

    annotator: str = "gt"
    tracker: str = "gt"
    inpainter: str = "telea"
    dilation: int = 5
    beta: float = 0.0
    beta_scheme: str = "cut"
    strategy: str = "all"
    seed: int = 0
    annotator_options: dict = field(default_factory=dict)
    tracker_options: dict = field(default_factory=dict)
    inpainter_options: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        ANNOTATORS.get(self.annotator)
        TRACKERS.get(self.tracker)
        INPAINTERS.get(self.inpainter)
        if not 0.0 <= self.beta < 1.0:
            raise ValueError(f"beta must lie in [0, 1), got {self.beta}")
        if self.beta_scheme not in BETA_SCHEMES:
            raise ValueError(f"beta_scheme must be one of {BETA_SCHEMES}, got {self.beta_scheme!r}")
        if self.dilation < 0:
            raise ValueError(f"dilation must be >= 0, got {self.dilation}")


class Track2Mask:
    """Every camera of the observation is a view with its own annotation and tracker (multi-view
    PCD masks and inpaints each view). A view where no task object is visible is not a failure: a
    step is ``ok`` when at least one view has a non-empty mask, and views without one pass unmasked."""

    def __init__(self, cfg: Track2MaskConfig = Track2MaskConfig()):
        self.cfg = cfg
        self.tracker = TRACKERS.get(cfg.tracker)(**cfg.tracker_options)
        self.inpaint = INPAINTERS.get(cfg.inpainter)(**cfg.inpainter_options)
        self.annotate = ANNOTATORS.get(cfg.annotator)

    def reset(self, first_obs: Observation, instruction: str, objects: tuple[str, ...],
              subtasks: tuple[tuple[str, ...], ...] = ()) -> None:
        t0 = time.perf_counter()
        self.cameras = tuple(first_obs.images)
        self.camera = self.cameras[0]  # the main view (annotated first: single-view runs are unchanged)
        self.rng = np.random.default_rng(self.cfg.seed)
        self.direction = float(self.rng.uniform(0, 2 * np.pi))
        self.views: dict[str, tuple] = {}
        for cam in self.cameras:
            found = self.annotate(first_obs, cam, objects, self.rng, **self.cfg.annotator_options)
            found = {noun: ann for noun, ann in found.items() if ann is not None}
            tracker = self.tracker if cam == self.camera else TRACKERS.get(self.cfg.tracker)(**self.cfg.tracker_options)
            if found:
                tracker.reset(first_obs, cam, found)
            self.views[cam] = (tracker, found)
        self.found = self.views[self.camera][1]
        seen = {noun for _, found in self.views.values() for noun in found}
        self.missing = tuple(n for n in objects if n not in seen)
        self.strategy = StrategyState(self.cfg.strategy, tuple(objects), subtasks)
        # The placebo control: per view, a seeded offset chosen on the first masked frame (see mask()).
        self.placebo = {} if self.cfg.annotator == "placebo" else None
        self.placebo_rng = np.random.default_rng([self.cfg.seed, 0x91ACEB0])
        self.reset_ms = 1e3 * (time.perf_counter() - t0)

    def _forbidden(self, obs: Observation, camera: str) -> np.ndarray:
        """Where a placebo mask may not go: the task objects (dilated like a mask) and the robot."""
        if camera not in obs.segmentation:
            raise ValueError(f"annotator 'placebo' needs the simulator's segmentation of camera {camera!r}")
        ids = [i for group in obs.object_ids.values() for i in group]
        seg = obs.segmentation[camera]
        return dilate(np.isin(seg, ids), self.cfg.dilation) | np.isin(seg, obs.robot_ids)

    def combine(self, obs: Observation, masks: dict[str, np.ndarray], camera: str) -> np.ndarray:
        h, w = obs.images[camera].shape[:2]
        out = np.zeros((h, w), bool)
        for noun in self.strategy.active():
            if noun in masks:
                m = exclude_fraction(masks[noun], self.cfg.beta, self.cfg.beta_scheme, self.direction, self.rng)
                out |= dilate(m, self.cfg.dilation)
        if obs.robot_ids and camera in obs.segmentation:
            out &= ~np.isin(obs.segmentation[camera], obs.robot_ids)  # the robot is never masked
        return out

    def mask(self, obs: Observation) -> MaskResult:
        timings = {"track_ms": 0.0, "post_ms": 0.0, "inpaint_ms": 0.0}
        self.strategy.update(float(obs.proprio[3]))
        images, masks = dict(obs.images), {}
        for cam, (tracker, found) in self.views.items():
            t0 = time.perf_counter()
            tracked = tracker.track(obs) if found else {}
            t1 = time.perf_counter()
            masks[cam] = self.combine(obs, tracked, cam)
            if self.placebo is not None:  # the control: the same mask, moved off the objects and robot
                forbidden = self._forbidden(obs, cam)
                if cam not in self.placebo and masks[cam].any():  # placed once, where the mask first shows
                    self.placebo[cam] = placebo_offset(masks[cam], forbidden, self.placebo_rng)
                offset = self.placebo.get(cam)
                moved = shift_mask(masks[cam], offset) if offset else np.zeros_like(masks[cam])
                masks[cam] = moved & ~forbidden
            t2 = time.perf_counter()
            if masks[cam].any():
                images[cam] = self.inpaint(obs.images[cam], masks[cam])
            t3 = time.perf_counter()
            for key, ms in (("track_ms", t1 - t0), ("post_ms", t2 - t1), ("inpaint_ms", t3 - t2)):
                timings[key] += 1e3 * ms
        if obs.step == 0:
            timings["annotate_ms"] = self.reset_ms
        ok = any(m.any() for m in masks.values())
        return MaskResult(obs.with_images(images), masks, ok, timings)


@MASKERS.register("track2mask")
def build_track2mask(**options) -> Track2Mask:
    return Track2Mask(Track2MaskConfig(**options))
