"""`pcd train --family flow`: flow matching (π0's objective) on recorded demonstrations.

Reproducible: one seeded generator draws the batches, the augmentation, the noise and π0's
Beta(1.5, 1) flow times. Targets are chunks of the next ``horizon`` expert actions.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import torch

from workers.policies.ar.train import TrainConfig
from workers.policies.base import write_checkpoint
from workers.policies.data import action_chunks, build_net, fit, random_shift, start_training
from workers.policies.flow.configuration import FlowPolicyConfig
from workers.policies.flow.modeling import FlowPolicyNet
from workers.policies.flow.policy import FAMILY


def train(cfg: TrainConfig, model_cfg: FlowPolicyConfig | None = None) -> dict:
    gen, data = start_training(cfg)
    net = build_net(cfg, data, FAMILY, FlowPolicyConfig, FlowPolicyNet, model_cfg)
    model_cfg = net.cfg
    net.train()
    images, proprio, words = data["images"], data["proprio"], data["words"]
    chunks = torch.from_numpy(action_chunks(data["actions"], data["episode"], model_cfg.horizon).astype(np.float32))

    def batch_loss(idx, gen):
        return net.loss(random_shift(images[idx], cfg.shift, gen), proprio[idx], words[idx], chunks[idx], gen)

    result = fit(net, cfg, len(chunks), batch_loss, gen, FAMILY)
    summary = {"train": asdict(cfg), "episodes": int(data["episodes"]), "frames": len(chunks), **result}
    write_checkpoint(cfg.out, FAMILY, model_cfg.to_dict(), net.state_dict(), summary)
    return summary
