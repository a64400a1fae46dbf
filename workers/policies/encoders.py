"""Observation encoder shared by the in-house policy families: a small CNN with a spatial-softmax
head on the image (where things are), an MLP on proprioception, a bag of instruction words.

The modules are attached to the owning network under fixed names (encoder, proprio, words,
context), so every family's checkpoints have the same keys for this part.
"""

from __future__ import annotations

import torch
from torch import nn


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


def attach_obs_encoder(net: nn.Module, channels: int, keypoints: int, proprio_dim: int, vocab_size: int,
                       width: int, views: int = 1) -> None:
    """One CNN shared by all ``views`` (each view's keypoints are concatenated)."""
    c = channels
    net.encoder = nn.Sequential(
        nn.Conv2d(3, c // 2, 5, stride=2, padding=2), nn.GELU(),
        nn.Conv2d(c // 2, c, 3, stride=2, padding=1), nn.GroupNorm(8, c), nn.GELU(),
        nn.Conv2d(c, c, 3, padding=1), nn.GroupNorm(8, c), nn.GELU(),
        nn.Conv2d(c, keypoints, 3, padding=1),
        SpatialSoftmax(),
    )
    net.proprio = nn.Sequential(nn.Linear(proprio_dim, 64), nn.GELU())
    net.words = nn.EmbeddingBag(vocab_size, 64, mode="mean", padding_idx=0)
    net.context = nn.Sequential(nn.Linear(2 * keypoints * views + 128, width), nn.GELU(), nn.Linear(width, width))


def encode_obs(net: nn.Module, images: torch.Tensor, proprio: torch.Tensor, words: torch.Tensor) -> torch.Tensor:
    """images [B, H, W, 3] or [B, V, H, W, 3] (uint8 or float, 0..255), proprio [B, P], words [B, L]
    -> context [B, width]."""
    b = images.shape[0]
    flat = images.reshape(-1, *images.shape[-3:])  # [B * V, H, W, 3]
    x = flat.permute(0, 3, 1, 2).float() / 127.5 - 1.0
    keypoints = net.encoder(x).reshape(b, -1)
    feats = torch.cat([keypoints, net.proprio(proprio), net.words(words)], dim=1)
    return net.context(feats)
