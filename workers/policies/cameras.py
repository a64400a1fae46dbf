"""Which camera views a policy sees, and their tensors. One view: images [B, H, W, 3]; several
(multi-view, e.g. base + wrist): [B, V, H, W, 3], in the config's order."""

from __future__ import annotations

import numpy as np


def check_cameras(cameras) -> tuple[str, ...]:
    cameras = tuple(cameras)
    if not cameras or not all(isinstance(c, str) and c for c in cameras) or len(set(cameras)) != len(cameras):
        raise ValueError(f"cameras must be distinct non-empty names, got {cameras!r}")
    return cameras


def view_images(obs_batch, cameras: tuple[str, ...]):
    import torch  # lazy: torch (seconds to import) only where tensors are made

    missing = [c for c in cameras if c not in obs_batch[0].images]
    if missing:
        raise KeyError(f"the policy sees cameras {list(cameras)}, the observation has {list(obs_batch[0].images)} "
                       f"(missing {missing}; a multi-view policy needs a task with those views, e.g. *_wrist)")
    views = [torch.from_numpy(np.stack([o.images[c] for o in obs_batch])) for c in cameras]
    return views[0] if len(views) == 1 else torch.stack(views, dim=1)


def with_main_view(main, obs_batch, cameras: tuple[str, ...]):
    """``main`` (a float [B, H, W, 3] tensor, e.g. one saliency differentiates) as the first view, the
    other views from the observations."""
    import torch  # lazy: torch (seconds to import) only where tensors are made

    if len(cameras) == 1:
        return main
    rest = [torch.from_numpy(np.stack([o.images[c] for o in obs_batch])).float() for c in cameras[1:]]
    return torch.stack([main, *rest], dim=1)


def check_action_scale(scale, action_dim: int) -> tuple[float, ...]:
    """A sample policy's per-dim action divisor: ``action_dim`` positive numbers."""
    scale = tuple(float(v) for v in scale)
    if len(scale) != action_dim or not all(v > 0 for v in scale):
        raise ValueError(f"action_scale must be {action_dim} positive numbers (one per action dim), got {scale!r}")
    return scale
