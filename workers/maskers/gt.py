"""Ground-truth masker: the simulator's segmentation of the task objects, dilated, minus the robot,
inpainted with OpenCV (Telea or Navier-Stokes). The oracle of Track2Mask's ablations."""

from __future__ import annotations

import time
from dataclasses import dataclass

import cv2
import numpy as np

from workers.maskers.base import MASKERS, MaskResult
from workers.registry import Registry
from workers.simulators.base import Observation

INPAINTERS: Registry = Registry("inpainter")


@INPAINTERS.register("telea")
def telea(image: np.ndarray, mask: np.ndarray, radius: int = 3) -> np.ndarray:
    return cv2.inpaint(image, mask.astype(np.uint8), radius, cv2.INPAINT_TELEA)


@INPAINTERS.register("ns")
def navier_stokes(image: np.ndarray, mask: np.ndarray, radius: int = 3) -> np.ndarray:
    return cv2.inpaint(image, mask.astype(np.uint8), radius, cv2.INPAINT_NS)


def dilate(mask: np.ndarray, pixels: int) -> np.ndarray:
    if pixels <= 0:
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * pixels + 1, 2 * pixels + 1))
    return cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)


@dataclass(frozen=True)
class GTMaskerConfig:
    """``dilation``: pixels added around each object (the reference uses ~5).
    ``inpainter``: a name in INPAINTERS. ``radius``: the inpainting neighbourhood."""

    inpainter: str = "telea"
    dilation: int = 5
    radius: int = 3

    def __post_init__(self) -> None:
        INPAINTERS.get(self.inpainter)  # raises with a did-you-mean on a typo
        if self.dilation < 0 or self.radius < 1:
            raise ValueError(f"dilation must be >= 0 and radius >= 1, got {self.dilation}, {self.radius}")


class GTMasker:
    """Example:
        masker = GTMasker(GTMaskerConfig(inpainter="telea"))
        masker.reset(obs, "pick up the red cube", ("red cube",))
        result = masker.mask(obs)          # result.masked.images["base_camera"]
    """

    def __init__(self, cfg: GTMaskerConfig = GTMaskerConfig()):
        self.cfg = cfg
        self._inpaint = INPAINTERS.get(cfg.inpainter)
        self._objects: tuple[str, ...] = ()

    def reset(self, first_obs: Observation, instruction: str, objects: tuple[str, ...]) -> None:
        missing = [o for o in objects if o not in first_obs.object_ids]
        if missing:
            raise KeyError(f"objects {missing} have no segmentation ids (known: {sorted(first_obs.object_ids)})")
        self._objects = tuple(objects)

    def object_mask(self, obs: Observation, camera: str) -> np.ndarray:
        seg = obs.segmentation[camera]
        ids = [i for o in self._objects for i in obs.object_ids[o]]
        mask = dilate(np.isin(seg, ids), self.cfg.dilation)
        return mask & ~np.isin(seg, obs.robot_ids)  # the robot is never masked

    def mask(self, obs: Observation) -> MaskResult:
        t0 = time.perf_counter()
        masks = {cam: self.object_mask(obs, cam) for cam in obs.images}
        t1 = time.perf_counter()
        images = {cam: self._inpaint(img, masks[cam], self.cfg.radius) if masks[cam].any() else img
                  for cam, img in obs.images.items()}
        t2 = time.perf_counter()
        ok = any(m.any() for m in masks.values())
        return MaskResult(obs.with_images(images), masks, ok,
                          {"segment_ms": 1e3 * (t1 - t0), "inpaint_ms": 1e3 * (t2 - t1)})


@MASKERS.register("gt")
def build_gt_masker(inpainter: str = "telea", dilation: int = 5, radius: int = 3) -> GTMasker:
    return GTMasker(GTMaskerConfig(inpainter=inpainter, dilation=dilation, radius=radius))
