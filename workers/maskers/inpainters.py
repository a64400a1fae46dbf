"""Inpainters: fill the masked pixels so the object is gone, not painted black.

- ``telea``: OpenCV, Telea's fast marching, radius 3 (the reference).
- ``ns``: OpenCV, Navier-Stokes, radius 3.
- ``lama``: a user's TorchScript LaMa file, called as ``lama(image [1,3,H,W] in [0,1],
  mask [1,1,H,W] in {0,1}) -> [1,3,H,W]`` (the convention of the public big-lama TorchScript
  exports); H and W are padded to a multiple of 8.
"""

from __future__ import annotations

import functools
import os

import cv2
import numpy as np

from workers.registry import Registry

INPAINTERS: Registry = Registry("inpainter")


@INPAINTERS.register("telea")
def build_telea(radius: int = 3, **_):
    return lambda image, mask: cv2.inpaint(image, mask.astype(np.uint8), radius, cv2.INPAINT_TELEA)


@INPAINTERS.register("ns")
def build_navier_stokes(radius: int = 3, **_):
    return lambda image, mask: cv2.inpaint(image, mask.astype(np.uint8), radius, cv2.INPAINT_NS)


class LamaInpainter:
    """A user's TorchScript LaMa. torch.jit.load reads TorchScript code and weights, not pickles."""

    def __init__(self, path: str, threads: int = 1):
        import torch  # lazy: torch (seconds to import) only where tensors are made

        if not path or not os.path.isfile(path):
            raise FileNotFoundError(f"inpainter 'lama' needs a TorchScript file (option lama_path); got {path!r}")
        self.module = torch.jit.load(path, map_location="cpu").eval()
        self.threads = threads

    def __call__(self, image: np.ndarray, mask: np.ndarray) -> np.ndarray:
        import torch  # lazy: torch (seconds to import) only where tensors are made

        h, w = image.shape[:2]
        ph, pw = (-h) % 8, (-w) % 8
        img = np.pad(image, ((0, ph), (0, pw), (0, 0)), mode="reflect")
        msk = np.pad(mask.astype(np.float32), ((0, ph), (0, pw)))
        x = torch.from_numpy(img).permute(2, 0, 1)[None].float() / 255.0
        m = torch.from_numpy(msk)[None, None]
        with torch.inference_mode():
            out = self.module(x, m)[0, :, :h, :w].clamp(0, 1)
        filled = (out.permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
        return np.where(mask[..., None], filled, image)


@INPAINTERS.register("lama", weights="lama_path")  # model weights: heavy
@functools.cache  # one TorchScript module per process, shared by every episode's masker
def build_lama(lama_path: str | None = None):
    return LamaInpainter(lama_path)
