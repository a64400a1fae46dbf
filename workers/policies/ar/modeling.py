"""The network: CNN + spatial softmax image encoder, proprio and instruction embeddings, and an
autoregressive head that scores the bins of action dim d given the tokens chosen for dims < d."""

from __future__ import annotations

import torch
from torch import nn

from workers.policies.ar.configuration import ARPolicyConfig


class SpatialSoftmax(nn.Module):
    """Expected (x, y) image coordinate of each feature map: a compact 'where is it' code."""

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        b, c, h, w = features.shape
        attn = torch.softmax(features.flatten(2), dim=-1).view(b, c, h, w)
        ys = torch.linspace(-1, 1, h, device=features.device)
        xs = torch.linspace(-1, 1, w, device=features.device)
        x = (attn.sum(2) * xs).sum(-1)
        y = (attn.sum(3) * ys).sum(-1)
        return torch.cat([x, y], dim=1)


class ARPolicyNet(nn.Module):
    def __init__(self, cfg: ARPolicyConfig):
        super().__init__()
        self.cfg = cfg
        c = cfg.channels
        self.encoder = nn.Sequential(
            nn.Conv2d(3, c // 2, 5, stride=2, padding=2), nn.GELU(),
            nn.Conv2d(c // 2, c, 3, stride=2, padding=1), nn.GroupNorm(8, c), nn.GELU(),
            nn.Conv2d(c, c, 3, padding=1), nn.GroupNorm(8, c), nn.GELU(),
            nn.Conv2d(c, cfg.keypoints, 3, padding=1),
            SpatialSoftmax(),
        )
        self.proprio = nn.Sequential(nn.Linear(cfg.proprio_dim, 64), nn.GELU())
        self.words = nn.EmbeddingBag(cfg.vocab_size, 64, mode="mean", padding_idx=0)
        self.context = nn.Sequential(nn.Linear(2 * cfg.keypoints + 128, cfg.width), nn.GELU(),
                                     nn.Linear(cfg.width, cfg.width))
        self.dim_embed = nn.Embedding(cfg.num_dims, cfg.width)
        self.token_embed = nn.Embedding(cfg.num_dims * cfg.num_bins, cfg.width)
        self.head = nn.Sequential(nn.GELU(), nn.Linear(cfg.width, cfg.width), nn.GELU(),
                                  nn.Linear(cfg.width, cfg.num_bins))

    def encode(self, images: torch.Tensor, proprio: torch.Tensor, words: torch.Tensor) -> torch.Tensor:
        """images uint8 [B, H, W, 3], proprio [B, P], words [B, L] -> context [B, width]."""
        x = images.permute(0, 3, 1, 2).float() / 127.5 - 1.0
        feats = torch.cat([self.encoder(x), self.proprio(proprio), self.words(words)], dim=1)
        return self.context(feats)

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
