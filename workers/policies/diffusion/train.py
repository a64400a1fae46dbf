"""`pcd train --family diffusion`: denoising score matching on recorded demonstrations.

Reproducible: fixed seed for weights, batches, noise and augmentation. Targets are chunks of the
next ``horizon`` expert actions (padded with the episode's last action).
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import torch

from workers.policies.ar.train import TrainConfig
from workers.policies.base import write_checkpoint
from workers.policies.data import action_chunks, build_net, fit, random_shift, start_training
from workers.policies.diffusion.configuration import DiffusionPolicyConfig
from workers.policies.diffusion.modeling import DiffusionPolicyNet
from workers.policies.diffusion.policy import FAMILY


def train(cfg: TrainConfig, model_cfg: DiffusionPolicyConfig | None = None) -> dict:
    gen, data = start_training(cfg)
    net = build_net(cfg, data, FAMILY, DiffusionPolicyConfig, DiffusionPolicyNet, model_cfg)
    model_cfg = net.cfg
    images, proprio, words = data["images"], data["proprio"], data["words"]
    chunks = torch.from_numpy(action_chunks(data["actions"], data["episode"], model_cfg.horizon).astype(np.float32))

    def batch_loss(idx, gen):
        ctx = net.encode(random_shift(images[idx], cfg.shift, gen), proprio[idx], words[idx])
        return net.loss(ctx, chunks[idx], gen)

    result = fit(net, cfg, len(chunks), batch_loss, gen, FAMILY)
    summary = {"train": asdict(cfg), "episodes": int(data["episodes"]), "frames": len(chunks), **result}
    write_checkpoint(cfg.out, FAMILY, model_cfg.to_dict(), net.state_dict(), summary)
    return summary
