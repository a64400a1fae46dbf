"""`pcd train --family ar`: behaviour cloning of the token policy on recorded demonstrations.

Reproducible: fixed seed for weights, batches and augmentation; one thread count. Cross-entropy on
Gaussian-smoothed bin targets (sigma in bins), +-shift pixels of random translation.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F

from workers.policies.ar.configuration import ARPolicyConfig
from workers.policies.ar.modeling import ARPolicyNet
from workers.policies.ar.policy import FAMILY, action_to_tokens
from workers.policies.base import write_checkpoint
from workers.policies.data import build_net, fit, random_shift, start_training


@dataclass(frozen=True)
class TrainConfig:
    demos: str
    out: str
    steps: int = 4000
    batch_size: int = 64
    lr: float = 1e-3
    weight_decay: float = 1e-4
    seed: int = 0
    threads: int = 2
    sigma_bins: float = 2.0
    shift: int = 4
    log_every: int = 200
    cameras: tuple[str, ...] = ("base_camera",)  # several = a multi-view policy (demos must have the views)
    init: str | None = None  # a checkpoint of the same family to fine-tune (None: fresh weights)
    encoder: str | None = None  # the diffusion family's image encoder, cnn | vit (None: the config's default)
    prediction: str | None = None  # the diffusion family's denoiser target, epsilon | sample (None: default / init's)


def soft_targets(tokens: torch.Tensor, num_bins: int, sigma: float) -> torch.Tensor:
    bins = torch.arange(num_bins, dtype=torch.float32)
    w = torch.exp(-0.5 * ((bins - tokens[..., None].float()) / sigma) ** 2)
    return w / w.sum(-1, keepdim=True)


def train(cfg: TrainConfig, model_cfg: ARPolicyConfig | None = None) -> dict:
    gen, data = start_training(cfg)
    net = build_net(cfg, data, FAMILY, ARPolicyConfig, ARPolicyNet, model_cfg)
    model_cfg = net.cfg
    images, proprio, words = data["images"], data["proprio"], data["words"]
    tokens = torch.from_numpy(action_to_tokens(data["actions"], model_cfg.num_bins))

    def batch_loss(idx, gen):
        ctx = net.encode(random_shift(images[idx], cfg.shift, gen), proprio[idx], words[idx])
        logits = net.teacher_forced_logits(ctx, tokens[idx])
        target = soft_targets(tokens[idx], model_cfg.num_bins, cfg.sigma_bins)
        return -(target * F.log_softmax(logits, -1)).sum(-1).mean()

    result = fit(net, cfg, len(tokens), batch_loss, gen, FAMILY)
    summary = {"train": asdict(cfg), "episodes": int(data["episodes"]), "frames": len(tokens), **result}
    write_checkpoint(cfg.out, FAMILY, model_cfg.to_dict(), net.state_dict(), summary)
    return summary
