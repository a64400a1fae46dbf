"""The autoregressive token policy behind the black-box contract, plus the per-step session that
PCD's dim-by-dim decode drives (original and masked observations in one batch of 2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from workers.contract import action_to_tokens, tokens_to_values
from workers.policies.ar.configuration import ARPolicyConfig
from workers.policies.ar.modeling import ARPolicyNet
from workers.policies.base import load_net, obs_tensors
from workers.policies.cameras import with_main_view
from workers.simulators.base import Observation

FAMILY = "ar"


class ARPolicy:
    """Example:
        policy = ARPolicy.from_checkpoint("checkpoints/ar_pick_cube")
        probs = policy.action_distribution([obs], "pick up the red cube")   # [1, 7, 256]
    """

    family = FAMILY

    def __init__(self, net: ARPolicyNet):
        self.net = net.eval()
        self.cfg = net.cfg
        self.num_dims, self.num_bins = self.cfg.num_dims, self.cfg.num_bins

    @classmethod
    def from_checkpoint(cls, directory: str | Path) -> ARPolicy:
        return cls(load_net(directory, FAMILY, ARPolicyConfig, ARPolicyNet))

    @torch.no_grad()
    def encode(self, obs_batch: list[Observation], instruction: str | list[str]) -> torch.Tensor:
        return self.net.encode(*obs_tensors(obs_batch, instruction, self.cfg))

    row_instructions = True  # session() takes one instruction per observation (batched decisions)

    def session(self, obs_batch: list[Observation], instruction: str | list[str]):
        """next_logits(prefix[B, d]) -> logits[B, bins]; the images are encoded once per step."""
        context = self.encode(obs_batch, instruction)

        @torch.no_grad()
        def next_logits(prefix: np.ndarray) -> np.ndarray:
            return self.net.next_logits(context, torch.from_numpy(prefix)).double().numpy()

        return next_logits

    def action_distribution(self, obs_batch: list[Observation], instruction: str) -> np.ndarray:
        next_logits = self.session(obs_batch, instruction)
        prefix = np.zeros((len(obs_batch), 0), dtype=np.int64)
        probs = []
        for _ in range(self.num_dims):
            logits = next_logits(prefix)
            p = np.exp(logits - logits.max(-1, keepdims=True))
            probs.append(p / p.sum(-1, keepdims=True))
            prefix = np.concatenate([prefix, logits.argmax(-1)[:, None]], axis=1)
        return np.stack(probs, axis=1)

    def action_scores(self, images: torch.Tensor, obs_batch: list[Observation], instruction: str,
                      action: np.ndarray | None = None, seed: int = 0) -> torch.Tensor:
        """Differentiable in ``images`` (float [B, H, W, 3], 0..255): the log-probability of each dim's
        token of ``action`` (default: the greedy action), teacher-forced: [B, D] (saliency)."""
        _, proprio, words = obs_tensors(obs_batch, instruction, self.cfg)
        if action is None:
            action = self.tokens_to_action(self.action_distribution(obs_batch[:1], instruction)[0].argmax(-1))
        tokens = torch.from_numpy(action_to_tokens(np.asarray(action), self.num_bins))[None].expand(len(obs_batch), -1)
        views = with_main_view(images, obs_batch, self.cfg.cameras)
        logits = self.net.teacher_forced_logits(self.net.encode(views, proprio, words), tokens)
        return torch.log_softmax(logits, -1).gather(-1, tokens[..., None])[..., 0]

    def tokens_to_action(self, tokens: np.ndarray) -> np.ndarray:
        return tokens_to_values(tokens, self.num_bins).astype(np.float32)
