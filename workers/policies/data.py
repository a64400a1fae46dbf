"""Demonstration loading and augmentation shared by the policy families' trainers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from workers.policies.tokenizer import tokenize


def load_demos(directory: str | Path) -> dict[str, np.ndarray]:
    files = sorted(Path(directory).glob("episode_*.npz"))
    files = [f for f in files if not f.name.endswith(".tmp.npz")]
    if not files:
        raise FileNotFoundError(f"no demonstrations (episode_*.npz) in {directory}; run `pcd record` first")
    parts = {"images": [], "proprio": [], "actions": [], "words": [], "episode": []}
    for i, f in enumerate(files):
        with np.load(f) as d:
            n = len(d["actions"])
            parts["episode"].append(np.full(n, i, dtype=np.int64))
            parts["images"].append(d["images"])
            parts["proprio"].append(d["proprio"])
            parts["actions"].append(d["actions"])
            parts["words"].append(np.repeat(tokenize(str(d["instruction"]))[None], n, axis=0))
    out = {k: np.concatenate(v) for k, v in parts.items()}
    out["episodes"] = np.int64(len(files))
    return out


def random_shift(images: torch.Tensor, shift: int, gen: torch.Generator) -> torch.Tensor:
    if shift == 0:
        return images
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
