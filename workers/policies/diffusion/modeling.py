"""The diffusion network: the shared observation encoder and an MLP denoiser over the flattened
action chunk, conditioned on the observation context and the noise level. Sampling is DDIM
(deterministic given the initial noise) and supports classifier-free-style guidance between two
contexts (the CFG baseline: original vs masked image)."""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from workers.policies.data import action_chunks, scale_tensor
from workers.policies.diffusion.configuration import DiffusionPolicyConfig
from workers.policies.encoders import attach_obs_encoder, attach_vit_encoder, encode_obs


def cosine_alphas_cumprod(steps: int) -> torch.Tensor:
    s = 0.008
    t = torch.linspace(0, steps, steps + 1, dtype=torch.float64) / steps
    f = torch.cos((t + s) / (1 + s) * math.pi / 2) ** 2
    return (f[1:] / f[0]).clamp(1e-5, 0.9999).float()


def timestep_embedding(t: torch.Tensor, dim: int) -> torch.Tensor:
    half = dim // 2
    freqs = torch.exp(-math.log(10_000) * torch.arange(half, dtype=torch.float32) / half)
    args = t.float()[:, None] * freqs[None]
    return torch.cat([torch.sin(args), torch.cos(args)], dim=1)


class DiffusionPolicyNet(nn.Module):
    def __init__(self, cfg: DiffusionPolicyConfig):
        super().__init__()
        self.cfg = cfg
        if cfg.encoder == "vit":
            attach_vit_encoder(self, cfg.image_size, cfg.patch_size, cfg.vision_hidden, cfg.vision_layers, cfg.heads,
                               cfg.proprio_dim, cfg.vocab_size, cfg.width, views=len(cfg.cameras))
        else:
            attach_obs_encoder(self, cfg.channels, cfg.keypoints, cfg.proprio_dim, cfg.vocab_size, cfg.width,
                               views=len(cfg.cameras))
        flat = cfg.horizon * cfg.action_dim
        self.denoiser = nn.Sequential(
            nn.Linear(flat + cfg.width + 64, 512), nn.GELU(), nn.Linear(512, 512), nn.GELU(),
            nn.Linear(512, 512), nn.GELU(), nn.Linear(512, flat))
        self.register_buffer("alphas_cumprod", cosine_alphas_cumprod(cfg.train_steps), persistent=False)
        self.register_buffer("action_scale", scale_tensor(cfg), persistent=False)  # not saved: cfg holds it

    def encode(self, images, proprio, words) -> torch.Tensor:
        return encode_obs(self, images, proprio, words)

    def _out(self, x: torch.Tensor, t: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        b = x.shape[0]
        h = torch.cat([x.reshape(b, -1), context, timestep_embedding(t, 64)], dim=1)
        return self.denoiser(h).view_as(x)

    def eps(self, x: torch.Tensor, t: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """Predicted noise for noisy chunks x [B, H, D] at integer levels t [B] (from the predicted
        clean chunk where the denoiser outputs that: ``prediction="sample"``)."""
        out = self._out(x, t, context)
        if self.cfg.prediction == "epsilon":
            return out
        a = self.alphas_cumprod[t].view(-1, 1, 1)
        return (x - a.sqrt() * out) / (1 - a).sqrt()

    def loss(self, context: torch.Tensor, actions: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
        b = actions.shape[0]
        t = torch.randint(0, self.cfg.train_steps, (b,), generator=gen)
        noise = torch.randn(actions.shape, generator=gen)
        a = self.alphas_cumprod[t].view(b, 1, 1)
        noisy = a.sqrt() * actions + (1 - a).sqrt() * noise
        target = noise if self.cfg.prediction == "epsilon" else actions
        return ((self._out(noisy, t, context) - target) ** 2).mean()

    def sample(self, context: torch.Tensor, noise: torch.Tensor, context_uncond: torch.Tensor | None = None,
               guidance: float = 1.0, guidance_start: int = 0) -> torch.Tensor:
        """DDIM from ``noise`` [B, H, D] -> actions in the controller's units. With ``context_uncond``, from sampling
        step ``guidance_start`` on, eps = eps_u + guidance * (eps_c - eps_u) (eps_u: the masked image)."""
        steps = torch.linspace(self.cfg.train_steps - 1, 0, self.cfg.sample_steps).round().long()
        x = noise
        for i, t in enumerate(steps):
            tt = t.repeat(x.shape[0])
            eps = self.eps(x, tt, context)
            if context_uncond is not None and i >= guidance_start and guidance != 1.0:
                eps_u = self.eps(x, tt, context_uncond)
                eps = eps_u + guidance * (eps - eps_u)
            a = self.alphas_cumprod[t]
            a_prev = self.alphas_cumprod[steps[i + 1]] if i + 1 < len(steps) else torch.tensor(1.0)
            x0 = ((x - (1 - a).sqrt() * eps) / a.sqrt()).clamp(-1.5, 1.5)
            x = a_prev.sqrt() * x0 + (1 - a_prev).sqrt() * eps
        return x * self.action_scale

    # -- training (workers/policies/train.py) -------------------------------------------------------
    def training_targets(self, data: dict) -> torch.Tensor:
        """Each frame's next ``horizon`` expert actions [N, horizon, D] (padded with the episode's last), in the
        network's units (divided by ``cfg.action_scale``)."""
        chunks = action_chunks(data["actions"], data["episode"], self.cfg.horizon).astype(np.float32)
        return torch.from_numpy(chunks) / self.action_scale

    def training_loss(self, batch: dict, gen: torch.Generator, train_cfg) -> torch.Tensor:
        """Denoising score matching on the batch's chunks (noise levels and noise from ``gen``)."""
        ctx = self.encode(batch["images"], batch["proprio"], batch["words"])
        return self.loss(ctx, batch["targets"], gen)
