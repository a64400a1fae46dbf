"""The diffusion policy behind the black-box sample contract, plus the white-box CFG hook.

    policy = DiffusionPolicy.from_checkpoint("checkpoints/diffusion_pick_cube")
    x = policy.sample_actions([obs, masked_obs], instruction, n=24, seed=7)   # [2, 24, H, 7]

Each image is encoded once; its context is repeated n times and all B*n noises run in one batch.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from workers.policies.base import CheckpointError, read_checkpoint
from workers.policies.diffusion.configuration import DiffusionPolicyConfig
from workers.policies.diffusion.modeling import DiffusionPolicyNet
from workers.policies.tokenizer import tokenize
from workers.simulators.base import Observation

FAMILY = "diffusion"
CAMERA = "base_camera"


class DiffusionPolicy:
    family = FAMILY

    def __init__(self, net: DiffusionPolicyNet):
        self.net = net.eval()
        self.cfg = net.cfg

    @classmethod
    def from_checkpoint(cls, directory: str | Path) -> DiffusionPolicy:
        meta, state = read_checkpoint(directory, FAMILY)
        net = DiffusionPolicyNet(DiffusionPolicyConfig.from_dict(meta["config"]))
        try:
            net.load_state_dict(state, strict=True)
        except RuntimeError as err:
            raise CheckpointError(f"checkpoint {directory} does not fit DiffusionPolicyNet: {err}") from err
        return cls(net)

    @torch.no_grad()
    def _context(self, obs_batch: list[Observation], instruction: str) -> torch.Tensor:
        images = torch.from_numpy(np.stack([o.images[CAMERA] for o in obs_batch]))
        proprio = torch.from_numpy(np.stack([o.proprio for o in obs_batch]).astype(np.float32))
        words = torch.from_numpy(tokenize(instruction, self.cfg.vocab_size, self.cfg.max_words))
        return self.net.encode(images, proprio, words[None].expand(len(obs_batch), -1))

    def _noise(self, b: int, n: int, seed: int) -> torch.Tensor:
        gen = torch.Generator().manual_seed(int(seed))
        return torch.randn((b * n, self.cfg.horizon, self.cfg.action_dim), generator=gen)

    def sample_actions(self, obs_batch: list[Observation], instruction: str, n: int, seed: int) -> np.ndarray:
        """[B, n, H, D] action chunks; every observation gets the *same* n noises (paired samples)."""
        b = len(obs_batch)
        context = self._context(obs_batch, instruction).repeat_interleave(n, dim=0)
        noise = self._noise(1, n, seed).repeat(b, 1, 1)
        x = self.net.sample(context, noise)
        return x.view(b, n, self.cfg.horizon, self.cfg.action_dim).numpy()

    def sample_guided(self, obs: Observation, masked: Observation, instruction: str, n: int, seed: int,
                      guidance: float, start: int) -> np.ndarray:
        """White box for the CFG baseline: [n, H, D] with the masked image as the unconditional."""
        context = self._context([obs, masked], instruction)
        c, u = context[:1].repeat(n, 1), context[1:].repeat(n, 1)
        x = self.net.sample(c, self._noise(1, n, seed), context_uncond=u, guidance=guidance, guidance_start=start)
        return x.numpy()
