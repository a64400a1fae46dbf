"""The flow network: transformers' π0 with the project's own inputs (no hub processor).

``prefix`` runs the vision tower and the prefix model once per image and returns its KV cache;
``sample`` repeats that cache to as many rows as there are noises (``rows``: which prefix each
noise belongs to), so the 2N samples PCD needs cost one image encoding per image. Guidance (the
CFG baseline) mixes the velocities of two prefixes: v = v_u + w (v_c - v_u). Neither turns
gradients off (saliency differentiates through them): the policy wraps them in ``torch.no_grad``.
"""

from __future__ import annotations

import copy

import numpy as np
import torch
from torch import nn

from workers.policies.data import action_chunks, scale_tensor
from workers.policies.encoders import pixel_values
from workers.policies.flow.configuration import FlowPolicyConfig


class FlowPolicyNet(nn.Module):
    def __init__(self, cfg: FlowPolicyConfig):
        super().__init__()
        from transformers import PI0ForConditionalGeneration  # lazy: transformers only where its models are built

        self.cfg = cfg
        self.pi0 = PI0ForConditionalGeneration(cfg.pi0_config())
        self.register_buffer("action_scale", scale_tensor(cfg), persistent=False)  # not saved: cfg holds it

    def vision_tower(self) -> nn.Module:
        """π0's SigLIP tower (PaliGemma's): pixel_values [N, 3, H, W] in [-1, 1] -> last_hidden_state
        [N, tokens, hidden], the image tokens of the prefix (``pcd train --vision-from`` distils into it)."""
        return self.pi0.model.vlm.vision_tower

    def inputs(self, images: torch.Tensor, words: torch.Tensor) -> dict:
        """images uint8 [B, H, W, 3] (or [B, V, H, W, 3] for V views), words [B, L] -> π0 prefix inputs."""
        if images.ndim == 4:
            images = images[:, None]
        b, views = images.shape[:2]
        pixels = pixel_values(images)
        image_ids = torch.full((b, views * self.cfg.image_tokens), self.cfg.image_token_id, dtype=torch.long)
        input_ids = torch.cat([image_ids, words], dim=1)
        attention = torch.cat([torch.ones_like(image_ids), (words != 0).long()], dim=1)
        return dict(input_ids=input_ids, pixel_values=pixels, attention_mask=attention,
                    pixel_attention_mask=torch.ones(b, views, dtype=torch.bool))

    def loss(self, images, proprio, words, actions, gen: torch.Generator) -> torch.Tensor:
        b = actions.shape[0]
        noise = torch.randn(actions.shape, generator=gen)
        # π0's time distribution: Beta(1.5, 1) scaled into (0.001, 1), drawn from the seeded generator.
        t = _beta(b, 1.5, 1.0, gen) * 0.999 + 0.001
        out = self.pi0(state=proprio, noise=noise, timestep=t, actions=actions, **self.inputs(images, words))
        return out.loss

    def prefix(self, images, words):
        """(KV cache, attention mask) of the image + instruction prefix, one row per image."""
        inp = self.inputs(images, words)
        model = self.pi0.model
        embeds = model.embed_prefix(inp["input_ids"], inp["pixel_values"], inp["pixel_attention_mask"])
        mask = inp["attention_mask"]
        cache = model.vlm(inputs_embeds=embeds, attention_mask=mask, position_ids=mask.cumsum(-1) - 1,
                          token_type_ids=torch.zeros_like(embeds[..., 0]), use_cache=True).cache
        return cache, mask

    def _velocity(self, cache, mask, state, x, t):
        length = cache.get_seq_length()
        out = self.pi0(state=state, noise=x, timestep=torch.full((x.shape[0],), t), attention_mask=mask, cache=cache)
        cache.crop(length - cache.get_seq_length())  # keep the prefix only
        return out.logits

    def sample(self, prefix, proprio, rows: torch.Tensor, noise: torch.Tensor, uncond_rows: torch.Tensor | None = None,
               guidance: float = 1.0, guidance_start: int = 0) -> torch.Tensor:
        """Euler integration from t=1 (noise [R, H, D]) to t=0 -> actions in the controller's units; noise r uses
        prefix row ``rows[r]``.
        With ``uncond_rows``, from step ``guidance_start`` on, v = v_u + guidance * (v_c - v_u)."""
        cache, mask = _select(prefix, rows)
        state = proprio[rows]
        guided = uncond_rows is not None and guidance != 1.0
        if guided:
            cache_u, mask_u = _select(prefix, uncond_rows)
        x, steps = noise, self.cfg.sample_steps
        for i in range(steps):
            t = 1.0 - i / steps
            v = self._velocity(cache, mask, state, x, t)
            if guided and i >= guidance_start:
                v_u = self._velocity(cache_u, mask_u, proprio[uncond_rows], x, t)
                v = v_u + guidance * (v - v_u)
            x = x - v / steps
        return x * self.action_scale

    # -- training (workers/policies/train.py) -------------------------------------------------------
    def training_targets(self, data: dict) -> torch.Tensor:
        """Each frame's next ``horizon`` expert actions [N, horizon, D] (padded with the episode's last), in the
        network's units (divided by ``cfg.action_scale``)."""
        chunks = action_chunks(data["actions"], data["episode"], self.cfg.horizon).astype(np.float32)
        return torch.from_numpy(chunks) / self.action_scale

    def training_loss(self, batch: dict, gen: torch.Generator, train_cfg) -> torch.Tensor:
        """π0's flow-matching loss on the batch's chunks (noise and flow times from ``gen``)."""
        return self.loss(batch["images"], batch["proprio"], batch["words"], batch["targets"], gen)


def _select(prefix, rows: torch.Tensor):
    cache, mask = prefix
    cache = copy.copy(cache)
    cache.layers = [copy.copy(layer) for layer in cache.layers]
    cache.batch_select_indices(rows)
    return cache, mask[rows]


def _beta(n: int, a: float, b: float, gen: torch.Generator) -> torch.Tensor:
    """Beta(a, b) draws from a seeded generator (torch's Beta takes none): for b = 1, U^(1/a)."""
    if b != 1.0:
        raise NotImplementedError("only Beta(a, 1) is needed here")
    return torch.rand(n, generator=gen) ** (1.0 / a)
