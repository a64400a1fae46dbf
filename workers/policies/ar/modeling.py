"""The network: CNN + spatial softmax image encoder, proprio and instruction embeddings, and an
autoregressive head that scores the bins of action dim d given the tokens chosen for dims < d."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from workers.contract import action_to_tokens
from workers.policies.ar.configuration import ARPolicyConfig
from workers.policies.encoders import attach_obs_encoder, encode_obs


def soft_targets(tokens: torch.Tensor, num_bins: int, sigma: float) -> torch.Tensor:
    """Gaussian-smoothed one-hot targets over the bins (sigma in bins)."""
    bins = torch.arange(num_bins, dtype=torch.float32)
    w = torch.exp(-0.5 * ((bins - tokens[..., None].float()) / sigma) ** 2)
    return w / w.sum(-1, keepdim=True)


class ARPolicyNet(nn.Module):
    def __init__(self, cfg: ARPolicyConfig):
        super().__init__()
        self.cfg = cfg
        attach_obs_encoder(self, cfg.channels, cfg.keypoints, cfg.proprio_dim, cfg.vocab_size, cfg.width,
                           views=len(cfg.cameras))
        self.dim_embed = nn.Embedding(cfg.num_dims, cfg.width)
        self.token_embed = nn.Embedding(cfg.num_dims * cfg.num_bins, cfg.width)
        self.head = nn.Sequential(nn.GELU(), nn.Linear(cfg.width, cfg.width), nn.GELU(),
                                  nn.Linear(cfg.width, cfg.num_bins))

    def encode(self, images: torch.Tensor, proprio: torch.Tensor, words: torch.Tensor) -> torch.Tensor:
        """images uint8 [B, H, W, 3], proprio [B, P], words [B, L] -> context [B, width]."""
        return encode_obs(self, images, proprio, words)

    def _prefix_embedding(self, prefix: torch.Tensor) -> torch.Tensor:
        d = prefix.shape[1]
        offsets = torch.arange(d, device=prefix.device) * self.cfg.num_bins
        return self.token_embed(prefix + offsets).sum(1) if d else 0.0

    def next_logits(self, context: torch.Tensor, prefix: torch.Tensor) -> torch.Tensor:
        """Logits [B, bins] of dim d = prefix.shape[1] given the tokens prefix [B, d]."""
        d = prefix.shape[1]
        h = context + self.dim_embed.weight[d] + self._prefix_embedding(prefix)
        return self.head(h)

    def teacher_forced_logits(self, context: torch.Tensor, tokens: torch.Tensor) -> torch.Tensor:
        """All dims at once with the true earlier tokens: [B, D, bins] (training)."""
        b, dims = tokens.shape
        offsets = torch.arange(dims, device=tokens.device) * self.cfg.num_bins
        emb = self.token_embed(tokens + offsets)  # [B, D, W]
        prefix = torch.cumsum(emb, dim=1) - emb  # sum over dims < d
        h = context[:, None] + self.dim_embed.weight[None] + prefix
        return self.head(h)

    # -- training (workers/policies/train.py) -------------------------------------------------------
    def training_targets(self, data: dict) -> torch.Tensor:
        """Each frame's expert action as tokens [N, D]."""
        return torch.from_numpy(action_to_tokens(data["actions"], self.cfg.num_bins))

    def training_loss(self, batch: dict, gen: torch.Generator, train_cfg) -> torch.Tensor:
        """Cross-entropy of the teacher-forced logits on Gaussian-smoothed bin targets
        (``train_cfg.sigma_bins`` bins)."""
        ctx = self.encode(batch["images"], batch["proprio"], batch["words"])
        logits = self.teacher_forced_logits(ctx, batch["targets"])
        target = soft_targets(batch["targets"], self.cfg.num_bins, train_cfg.sigma_bins)
        return -(target * F.log_softmax(logits, -1)).sum(-1).mean()
