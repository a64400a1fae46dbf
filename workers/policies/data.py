"""Demonstrations: loading, augmentation and action chunks (the training loop is workers/policies/train.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from workers.policies.tokenizer import tokenize


def demo_files(directories: str | Path | list) -> list[Path]:
    """The finished episode files of one or more demo folders (a comma-separated string works too):
    several folders make a multi-task training set."""
    if isinstance(directories, (str, Path)):
        directories = [d for d in str(directories).split(",") if d]
    files = []
    for directory in directories:
        found = sorted(f for f in Path(directory).glob("episode_*.npz") if not f.name.endswith(".tmp.npz"))
        if not found:
            raise FileNotFoundError(f"no demonstrations (episode_*.npz) in {directory}; run `pcd record` first")
        files += found
    return files


def load_demos(directories: str | Path | list, cameras: tuple[str, ...] = ("base_camera",)) -> dict[str, np.ndarray]:
    """Frames of every demo; ``images`` is [N, H, W, 3], or [N, V, H, W, 3] for several ``cameras``
    (the first is the recording's main view, ``images``; the others its ``images_<camera>``)."""
    files = demo_files(directories)
    parts = {"images": [], "proprio": [], "actions": [], "words": [], "episode": []}
    for i, f in enumerate(files):
        with np.load(f) as d:
            n = len(d["actions"])
            parts["episode"].append(np.full(n, i, dtype=np.int64))
            if len(cameras) == 1:
                parts["images"].append(d["images"])
            else:
                missing = [c for c in cameras[1:] if f"images_{c}" not in d.files]
                if missing:
                    raise FileNotFoundError(f"{f} has no views {missing} (record a task that has them, e.g. *_wrist)")
                parts["images"].append(np.stack([d["images"], *(d[f"images_{c}"] for c in cameras[1:])], axis=1))
            parts["proprio"].append(d["proprio"])
            parts["actions"].append(d["actions"])
            parts["words"].append(np.repeat(tokenize(str(d["instruction"]))[None], n, axis=0))
    out = {k: np.concatenate(v) for k, v in parts.items()}
    out["episodes"] = np.int64(len(files))
    return out


def random_shift(images: torch.Tensor, shift: int, gen: torch.Generator) -> torch.Tensor:
    if shift == 0:
        return images
    if images.ndim == 5:  # views: each view of an item gets its own shift
        b, v = images.shape[:2]
        return random_shift(images.reshape(b * v, *images.shape[2:]), shift, gen).reshape(images.shape)
    b, h, w, _ = images.shape
    padded = F.pad(images.permute(0, 3, 1, 2).float(), (shift,) * 4, mode="replicate")
    offs = torch.randint(0, 2 * shift + 1, (b, 2), generator=gen)
    out = torch.stack([padded[i, :, y:y + h, x:x + w] for i, (y, x) in enumerate(offs.tolist())])
    return out.permute(0, 2, 3, 1).round().to(torch.uint8)



def action_chunks(actions: np.ndarray, episode: np.ndarray, horizon: int) -> np.ndarray:
    """[N, horizon, D]: for each frame, its next ``horizon`` actions within the same episode,
    padded with the episode's last action."""
    n = len(actions)
    idx = np.arange(n)[:, None] + np.arange(horizon)[None]
    last = np.zeros(n, dtype=np.int64)
    for e in np.unique(episode):
        where = np.nonzero(episode == e)[0]
        last[where] = where[-1]
    idx = np.minimum(idx, last[:, None])
    return actions[idx]


def action_scale(actions: np.ndarray) -> tuple[float, ...]:
    """Per action dim, the demos' largest magnitude (1.0 for a dim that never moves): the divisor that puts a
    sample policy's targets in [-1, 1] whatever the controller's units (SIMPLER's WidowX takes metres, a few
    centimetres a step; the tabletop controllers take [-1, 1] already). Diffusion and flow policies learn and
    sample in those units and multiply back (Octo and openpi normalise actions by dataset statistics too)."""
    peak = np.abs(np.asarray(actions, dtype=np.float64)).max(axis=0)
    return tuple(float(v) if v > 1e-6 else 1.0 for v in peak)


def scale_tensor(cfg) -> torch.Tensor:
    """[action_dim]: a sample policy config's action scale (ones where it has none)."""
    return torch.tensor(cfg.action_scale or (1.0,) * cfg.action_dim, dtype=torch.float32)
