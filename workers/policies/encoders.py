"""Observation encoders of the in-house policy families: a small CNN with a spatial-softmax head on
the image (where things are), an MLP on proprioception, a bag of instruction words.

The modules are attached to the owning network under fixed names (encoder, proprio, words,
context), so every family's checkpoints have the same keys for this part. ``attach_vit_encoder``
swaps the CNN for a SigLIP vision tower (transformers' ``SiglipVisionModel``, the flow family's
tower, under the name ``vision``): the diffusion family takes either (``DiffusionPolicyConfig.encoder``),
so that a study can tell what the image encoder does from what the action head does.
"""

from __future__ import annotations

import torch
from torch import nn


def pixel_values(images: torch.Tensor) -> torch.Tensor:
    """Camera frames [..., H, W, 3] (uint8 or float, 0..255) -> [..., 3, H, W] float in [-1, 1]: the one input
    convention of every image encoder here (the CNN, the SigLIP towers, π0's prefix)."""
    return images.movedim(-1, -3).float() / 127.5 - 1.0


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
    _attach_state_and_words(net, 2 * keypoints * views, proprio_dim, vocab_size, width)


PATCH_CODE = 16  # each ViT patch token is projected to this many numbers before the context MLP


def siglip_vision_fields(hidden: int, layers: int, heads: int, image_size: int, patch_size: int) -> dict:
    """The SigLIP vision-tower fields both ViT users set (the MLP is twice the width): the flow
    family's PaliGemma vision config and the diffusion family's ``attach_vit_encoder``."""
    return dict(hidden_size=hidden, intermediate_size=2 * hidden, num_hidden_layers=layers,
                num_attention_heads=heads, image_size=image_size, patch_size=patch_size)


def attach_vit_encoder(net: nn.Module, image_size: int, patch_size: int, hidden: int, layers: int, heads: int,
                       proprio_dim: int, vocab_size: int, width: int, views: int = 1) -> None:
    """A SigLIP tower (no pooling head) shared by all ``views``; every patch token, projected to
    ``PATCH_CODE`` numbers, goes to the context MLP in patch order, so where things are survives."""
    from transformers import SiglipVisionConfig, SiglipVisionModel  # lazy: transformers only where its models are built

    net.vision = SiglipVisionModel(SiglipVisionConfig(
        **siglip_vision_fields(hidden, layers, heads, image_size, patch_size), vision_use_head=False))
    net.patch_code = nn.Linear(hidden, PATCH_CODE)
    tokens = (image_size // patch_size) ** 2
    _attach_state_and_words(net, tokens * PATCH_CODE * views, proprio_dim, vocab_size, width)


def _attach_state_and_words(net: nn.Module, image_features: int, proprio_dim: int, vocab_size: int,
                            width: int) -> None:
    net.proprio = nn.Sequential(nn.Linear(proprio_dim, 64), nn.GELU())
    net.words = nn.EmbeddingBag(vocab_size, 64, mode="mean", padding_idx=0)
    net.context = nn.Sequential(nn.Linear(image_features + 128, width), nn.GELU(), nn.Linear(width, width))


def encode_obs(net: nn.Module, images: torch.Tensor, proprio: torch.Tensor, words: torch.Tensor) -> torch.Tensor:
    """images [B, H, W, 3] or [B, V, H, W, 3] (uint8 or float, 0..255), proprio [B, P], words [B, L]
    -> context [B, width]."""
    b = images.shape[0]
    flat = images.reshape(-1, *images.shape[-3:])  # [B * V, H, W, 3]
    x = pixel_values(flat)
    if hasattr(net, "vision"):  # attach_vit_encoder
        image = net.patch_code(net.vision(pixel_values=x).last_hidden_state).reshape(b, -1)
    else:
        image = net.encoder(x).reshape(b, -1)
    feats = torch.cat([image, net.proprio(proprio), net.words(words)], dim=1)
    return net.context(feats)
