"""Checkpoint I/O shared by every family (the black-box contracts themselves: workers.contract)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workers.policies.cameras import view_images
from workers.policies.tokenizer import tokenize
from workers.simulators.base import Observation

WEIGHTS_FILE = "model.safetensors"
CONFIG_FILE = "config.json"


def config_from_dict(cls, data: dict):
    """A frozen config dataclass from a checkpoint's dict, rejecting fields it does not have."""
    unknown = set(data) - set(cls.__dataclass_fields__)
    if unknown:
        raise ValueError(f"unknown {cls.__name__} fields {sorted(unknown)}")
    return cls(**data)


class CheckpointError(ValueError):
    """A checkpoint directory that is missing, incomplete or made for another model."""


def read_checkpoint(directory: str | Path, family: str) -> tuple[dict, dict]:
    """(config dict, state dict of tensors) from ``directory``; weights-only (safetensors, no pickle)."""
    from safetensors.torch import load_file  # lazy: torch (seconds to import) only where tensors are made

    directory = Path(directory)
    cfg_path, w_path = directory / CONFIG_FILE, directory / WEIGHTS_FILE
    for path in (cfg_path, w_path):
        if not path.is_file():
            raise CheckpointError(f"checkpoint {directory}: missing {path.name} (expected {CONFIG_FILE} "
                                  f"and {WEIGHTS_FILE}, as `pcd train` writes them)")
    meta = json.loads(cfg_path.read_text())
    if meta.get("family") != family:
        raise CheckpointError(f"checkpoint {directory} is for policy family {meta.get('family')!r}, "
                              f"not {family!r}")
    return meta, load_file(str(w_path))


def write_checkpoint(directory: str | Path, family: str, config: dict, state: dict, extra: dict) -> None:
    from safetensors.torch import save_file  # lazy: torch (seconds to import) only where tensors are made

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    save_file({k: v.detach().contiguous() for k, v in state.items()}, str(directory / WEIGHTS_FILE))
    meta = {"family": family, "config": config, **extra}
    (directory / CONFIG_FILE).write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")


def load_net(directory: str | Path, family: str, config_cls, net_cls):
    """Build ``net_cls(config)`` from a checkpoint's config.json and load its weights strictly."""
    meta, state = read_checkpoint(directory, family)
    net = net_cls(config_from_dict(config_cls, meta["config"]))
    try:
        net.load_state_dict(state, strict=True)
    except RuntimeError as err:
        raise CheckpointError(f"checkpoint {directory} does not fit {net_cls.__name__}: {err}") from err
    return net


@dataclass(frozen=True)
class SampleRequest:
    """One caller's share of a batched ``sample_many`` call: its observations (e.g. original and
    masked), instruction, number of samples and seed."""

    obs_batch: list
    instruction: str
    n: int
    seed: int


def paired_noise(b: int, n: int, seed: int, horizon: int, action_dim: int):
    """[b * n, horizon, action_dim]: the same n seeded noises for each of the b observations, so the
    original and masked image's samples are paired (their difference is the image's, not the noise's)."""
    import torch  # lazy: torch (seconds to import) only where tensors are made

    gen = torch.Generator().manual_seed(int(seed))
    return torch.randn((n, horizon, action_dim), generator=gen).repeat(b, 1, 1)


def flatten_requests(requests: list[SampleRequest], horizon: int, action_dim: int):
    """(observations, per-observation instructions, rows, noise) for one batched sampling pass:
    noise row r belongs to observation ``rows[r]``."""
    import torch  # lazy: torch (seconds to import) only where tensors are made

    obs = [o for r in requests for o in r.obs_batch]
    instructions = [r.instruction for r in requests for _ in r.obs_batch]
    rows, noises, start = [], [], 0
    for r in requests:
        b = len(r.obs_batch)
        rows.append(torch.arange(start, start + b).repeat_interleave(r.n))
        noises.append(paired_noise(b, r.n, r.seed, horizon, action_dim))
        start += b
    return obs, instructions, torch.cat(rows), torch.cat(noises)


def split_samples(x: np.ndarray, requests: list[SampleRequest]) -> list[np.ndarray]:
    """Undo ``flatten_requests``: request i's [B_i, n_i, H, D] slice of the batched samples."""
    out, at = [], 0
    for r in requests:
        k = len(r.obs_batch) * r.n
        out.append(x[at:at + k].reshape(len(r.obs_batch), r.n, *x.shape[1:]))
        at += k
    return out


def obs_tensors(obs_batch: list[Observation], instruction: str | list[str], cfg):
    """(images uint8 [B, H, W, 3] or [B, V, H, W, 3] for V views, proprio float32 [B, P], words int64
    [B, L]) for the encoders; ``instruction`` is one string for the batch or one per observation;
    ``cfg``: the policy config (vocab_size, max_words, cameras)."""
    import torch  # lazy: torch (seconds to import) only where tensors are made


    images = view_images(obs_batch, cfg.cameras)
    proprio = torch.from_numpy(np.stack([o.proprio for o in obs_batch]).astype(np.float32))
    vocab_size, max_words = cfg.vocab_size, cfg.max_words
    if isinstance(instruction, str):
        words = torch.from_numpy(tokenize(instruction, vocab_size, max_words))[None].expand(len(obs_batch), -1)
    else:
        if len(instruction) != len(obs_batch):
            raise ValueError(f"{len(instruction)} instructions for {len(obs_batch)} observations")
        words = torch.from_numpy(np.stack([tokenize(i, vocab_size, max_words) for i in instruction]))
    return images, proprio, words
