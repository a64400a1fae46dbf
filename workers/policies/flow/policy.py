"""The flow-matching (π0) policy behind the black-box sample contract, plus the white-box CFG hook.

    policy = FlowPolicy.from_checkpoint("checkpoints/flow_multitask")
    x = policy.sample_actions([obs, masked_obs], instruction, n=24, seed=7)   # [2, 24, H, 7]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from workers.policies.base import SampleRequest, flatten_requests, load_net, obs_tensors, paired_noise, split_samples
from workers.policies.cameras import with_main_view
from workers.policies.flow.configuration import FlowPolicyConfig
from workers.policies.flow.modeling import FlowPolicyNet
from workers.simulators.base import Observation

FAMILY = "flow"


class FlowPolicy:
    family = FAMILY

    def __init__(self, net: FlowPolicyNet):
        self.net = net.eval()
        self.cfg = net.cfg

    @classmethod
    def from_checkpoint(cls, directory: str | Path) -> FlowPolicy:
        return cls(load_net(directory, FAMILY, FlowPolicyConfig, FlowPolicyNet))

    def _tensors(self, obs_batch: list[Observation], instructions):
        return obs_tensors(obs_batch, instructions, self.cfg)

    @torch.no_grad()
    def sample_many(self, requests: list[SampleRequest]) -> list[np.ndarray]:
        """One vision + prefix pass over every image of every request, one batched Euler integration
        over all noises; request i gets [B_i, n_i, H, D] with its own seeded, paired noises."""
        obs, instructions, rows, noise = flatten_requests(requests, self.cfg.horizon, self.cfg.action_dim)
        images, proprio, words = self._tensors(obs, instructions)
        x = self.net.sample(self.net.prefix(images, words), proprio, rows, noise)
        return split_samples(x.numpy(), requests)

    def sample_actions(self, obs_batch: list[Observation], instruction: str, n: int, seed: int) -> np.ndarray:
        """[B, n, H, D] action chunks; every observation gets the *same* n noises (paired samples)."""
        return self.sample_many([SampleRequest(obs_batch, instruction, n, seed)])[0]

    @torch.no_grad()
    def sample_guided(self, obs: Observation, masked: Observation, instruction: str, n: int, seed: int,
                      guidance: float, start: int) -> np.ndarray:
        """White box for the CFG baseline: [n, H, D], the masked image's prefix as the unconditional."""
        images, proprio, words = self._tensors([obs, masked], instruction)
        prefix = self.net.prefix(images, words)
        noise = paired_noise(1, n, seed, self.cfg.horizon, self.cfg.action_dim)
        x = self.net.sample(prefix, proprio, torch.zeros(n, dtype=torch.long), noise,
                            uncond_rows=torch.ones(n, dtype=torch.long), guidance=guidance, guidance_start=start)
        return x.numpy()

    def action_scores(self, images: torch.Tensor, obs_batch: list[Observation], instruction: str,
                      action: np.ndarray | None = None, seed: int = 0) -> torch.Tensor:
        """Differentiable in ``images`` (float [B, H, W, 3], 0..255): the first action [B, D] integrated
        from the seeded noise (saliency)."""
        _, proprio, words = self._tensors(obs_batch, instruction)
        b = len(obs_batch)
        noise = paired_noise(b, 1, seed, self.cfg.horizon, self.cfg.action_dim)
        views = with_main_view(images, obs_batch, self.cfg.cameras)
        return self.net.sample(self.net.prefix(views, words), proprio, torch.arange(b), noise)[:, 0]
