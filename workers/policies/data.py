"""Demonstration loading, augmentation and the training loop shared by the policy families."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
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


def start_training(cfg) -> tuple[torch.Generator, dict]:
    """Seed everything, load the demos, and return (generator, data) with ``images`` uint8,
    ``proprio`` float32 and ``words`` int64 as tensors (the rest of ``data`` stays NumPy)."""
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    data = load_demos(cfg.demos, tuple(cfg.cameras))
    data["images"] = torch.from_numpy(data["images"])
    data["proprio"] = torch.from_numpy(data["proprio"].astype(np.float32))
    data["words"] = torch.from_numpy(data["words"])
    return gen, data


def shape_of(data: dict, cfg) -> dict:
    """The model-config fields the demos decide: image size, proprio size, the views."""
    return {"image_size": int(data["images"].shape[-2]), "proprio_dim": int(data["proprio"].shape[1]),
            "cameras": tuple(cfg.cameras)}


def build_net(cfg, data: dict, family: str, config_cls, net_cls, model_cfg=None):
    """The network to train: fresh from ``model_cfg`` (default: the demos' shapes), or, with
    ``cfg.init``, warm-started from that checkpoint of the same family (its config and weights; the
    demos must have its image size, proprio size and views). Fine-tuning a policy that already reads
    the objects is how #9's attempt 8 moves it onto scenes where the cue matters."""
    from workers.policies.base import load_net

    fields = {f.name for f in dataclasses.fields(config_cls)}
    encoder = getattr(cfg, "encoder", None)
    if encoder and "encoder" not in fields:
        raise ValueError(f"the {family} family has one image encoder; an encoder choice ({encoder!r}) is for "
                         "the diffusion family")
    prediction = getattr(cfg, "prediction", None)
    if prediction and "prediction" not in fields:
        raise ValueError(f"a denoiser target ({prediction!r}) is a diffusion family choice, not the {family} family's")
    if not cfg.init:
        chosen = {k: v for k, v in (("encoder", encoder), ("prediction", prediction)) if v}
        return net_cls(model_cfg or config_cls(**shape_of(data, cfg), **chosen))
    if model_cfg is not None:
        raise ValueError("give either a model config or a checkpoint to start from (init), not both")
    if encoder:
        raise ValueError(f"a fine-tune keeps its checkpoint's encoder; drop the encoder choice ({encoder!r}) or init")
    net = load_net(cfg.init, family, config_cls, net_cls)
    if prediction and prediction != net.cfg.prediction:
        # the same weights, the denoiser retrained toward the other target (#9, attempt 20)
        state = net.state_dict()
        net = net_cls(dataclasses.replace(net.cfg, prediction=prediction))
        net.load_state_dict(state, strict=True)
    want = shape_of(data, cfg)  # the configs keep cameras as a tuple, as shape_of does
    wrong = {k: (getattr(net.cfg, k), v) for k, v in want.items() if getattr(net.cfg, k) != v}
    if wrong:
        raise ValueError(f"init checkpoint {cfg.init} does not fit these demos: "
                         + ", ".join(f"{k} {a!r} (checkpoint) vs {b!r} (demos)" for k, (a, b) in wrong.items()))
    return net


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


MIN_ONE_CYCLE_STEPS = 10  # shorter runs (tests, smoke checks) train at a constant learning rate


def fit(net: torch.nn.Module, cfg, num_items: int, batch_loss: Callable, gen: torch.Generator, tag: str) -> dict:
    """AdamW + one-cycle LR (constant below MIN_ONE_CYCLE_STEPS) over ``cfg.steps`` batches of
    ``cfg.batch_size`` random items; ``batch_loss(idx, gen)`` returns the scalar loss of those items.
    Returns loss and time."""
    opt = torch.optim.AdamW(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    if cfg.steps >= MIN_ONE_CYCLE_STEPS:
        sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg.lr, total_steps=cfg.steps,
                                                    pct_start=max(0.05, 2 / cfg.steps))
    else:  # OneCycleLR divides by zero on 2 steps; a smoke run this short gets the constant rate
        sched = torch.optim.lr_scheduler.ConstantLR(opt, factor=1.0, total_iters=0)
    start, losses = time.time(), []
    for step in range(1, cfg.steps + 1):
        idx = torch.randint(0, num_items, (cfg.batch_size,), generator=gen)
        loss = batch_loss(idx, gen)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        losses.append(loss.item())
        if step % cfg.log_every == 0 or step == cfg.steps:
            print(f"[train {tag}] step {step}/{cfg.steps} loss {np.mean(losses[-cfg.log_every:]):.4f} "
                  f"{time.time() - start:.0f}s", flush=True)
    return {"final_loss": float(np.mean(losses[-cfg.log_every:])), "train_seconds": time.time() - start}
