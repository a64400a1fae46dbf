"""The diffusion policy behind the black-box sample contract, plus the white-box CFG hook.

    policy = DiffusionPolicy.from_checkpoint("checkpoints/diffusion_pick_cube")
    x = policy.sample_actions([obs, masked_obs], instruction, n=24, seed=7)   # [2, 24, H, 7]

Each image is encoded once; its context is repeated n times and all B*n noises run in one batch.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from workers.policies.base import SampleRequest, flatten_requests, load_net, obs_tensors, paired_noise, split_samples
from workers.policies.cameras import with_main_view
from workers.policies.diffusion.configuration import DiffusionPolicyConfig
from workers.policies.diffusion.modeling import DiffusionPolicyNet
from workers.simulators.base import Observation

FAMILY = "diffusion"


class DiffusionPolicy:
    family = FAMILY

    def __init__(self, net: DiffusionPolicyNet):
        self.net = net.eval()
        self.cfg = net.cfg

    @classmethod
    def from_checkpoint(cls, directory: str | Path) -> DiffusionPolicy:
        return cls(load_net(directory, FAMILY, DiffusionPolicyConfig, DiffusionPolicyNet))

    @torch.no_grad()
    def _context(self, obs_batch: list[Observation], instruction) -> torch.Tensor:
        return self.net.encode(*obs_tensors(obs_batch, instruction, self.cfg))

    @torch.no_grad()
    def sample_many(self, requests: list[SampleRequest]) -> list[np.ndarray]:
        """One encoder pass over every image of every request and one batched DDIM run over all
        noises; request i gets [B_i, n_i, H, D] with its own seeded, paired noises."""
        obs, instructions, rows, noise = flatten_requests(requests, self.cfg.horizon, self.cfg.action_dim)
        context = self._context(obs, instructions)
        return split_samples(self.net.sample(context[rows], noise).numpy(), requests)

    def sample_actions(self, obs_batch: list[Observation], instruction: str, n: int, seed: int) -> np.ndarray:
        """[B, n, H, D] action chunks; every observation gets the *same* n noises (paired samples)."""
        return self.sample_many([SampleRequest(obs_batch, instruction, n, seed)])[0]

    @torch.no_grad()
    def sample_guided(self, obs: Observation, masked: Observation, instruction: str, n: int, seed: int,
                      guidance: float, start: int) -> np.ndarray:
        """White box for the CFG baseline: [n, H, D] with the masked image as the unconditional."""
        context = self._context([obs, masked], instruction)
        c, u = context[:1].repeat(n, 1), context[1:].repeat(n, 1)
        noise = paired_noise(1, n, seed, self.cfg.horizon, self.cfg.action_dim)
        x = self.net.sample(c, noise, context_uncond=u, guidance=guidance, guidance_start=start)
        return x.numpy()

    def action_scores(self, images: torch.Tensor, obs_batch: list[Observation], instruction: str,
                      action: np.ndarray | None = None, seed: int = 0) -> torch.Tensor:
        """Differentiable in ``images`` (float [B, H, W, 3], 0..255): the first denoised action [B, D]
        from the seeded noise (saliency; ``action`` is not needed: the sample is a function of the image)."""
        _, proprio, words = obs_tensors(obs_batch, instruction, self.cfg)
        noise = paired_noise(len(obs_batch), 1, seed, self.cfg.horizon, self.cfg.action_dim)
        views = with_main_view(images, obs_batch, self.cfg.cameras)
        return self.net.sample(self.net.encode(views, proprio, words), noise)[:, 0]
