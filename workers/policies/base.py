"""Policy contracts (black box, as PCD needs) and checkpoint I/O shared by every family."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Protocol

import numpy as np

from workers.simulators.base import Observation

WEIGHTS_FILE = "model.safetensors"
CONFIG_FILE = "config.json"


class TokenPolicy(Protocol):
    """Autoregressive action-token policies (OpenVLA-style)."""

    num_dims: int
    num_bins: int

    def action_distribution(self, obs_batch: list[Observation], instruction: str) -> np.ndarray:
        """probs [B, D, bins], each dim greedily conditioned on the dims before it."""

    def tokens_to_action(self, tokens: np.ndarray) -> np.ndarray: ...


class CheckpointError(ValueError):
    """A checkpoint directory that is missing, incomplete or made for another model."""


def read_checkpoint(directory: str | Path, family: str) -> tuple[dict, dict]:
    """(config dict, state dict of tensors) from ``directory``; weights-only (safetensors, no pickle)."""
    from safetensors.torch import load_file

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
    from safetensors.torch import save_file

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    save_file({k: v.detach().contiguous() for k, v in state.items()}, str(directory / WEIGHTS_FILE))
    meta = {"family": family, "config": config, **extra}
    (directory / CONFIG_FILE).write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
