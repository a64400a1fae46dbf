"""`pcd train --family diffusion`: denoising score matching on recorded demonstrations.

Reproducible: fixed seed for weights, batches, noise and augmentation. Targets are chunks of the
next ``horizon`` expert actions (padded with the episode's last action).
"""

from __future__ import annotations

import time
from dataclasses import asdict

import numpy as np
import torch

from workers.policies.ar.train import TrainConfig
from workers.policies.base import write_checkpoint
from workers.policies.data import action_chunks, load_demos, random_shift
from workers.policies.diffusion.configuration import DiffusionPolicyConfig
from workers.policies.diffusion.modeling import DiffusionPolicyNet
from workers.policies.diffusion.policy import FAMILY


def train(cfg: TrainConfig, model_cfg: DiffusionPolicyConfig | None = None) -> dict:
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    data = load_demos(cfg.demos)
    model_cfg = model_cfg or DiffusionPolicyConfig(image_size=data["images"].shape[1],
                                                   proprio_dim=data["proprio"].shape[1])
    net = DiffusionPolicyNet(model_cfg)
    images = torch.from_numpy(data["images"])
    proprio = torch.from_numpy(data["proprio"].astype(np.float32))
    words = torch.from_numpy(data["words"])
    chunks = torch.from_numpy(action_chunks(data["actions"], data["episode"], model_cfg.horizon).astype(np.float32))
    opt = torch.optim.AdamW(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg.lr, total_steps=cfg.steps,
                                                pct_start=max(0.05, 2 / cfg.steps))
    start, losses = time.time(), []
    for step in range(1, cfg.steps + 1):
        idx = torch.randint(0, len(chunks), (cfg.batch_size,), generator=gen)
        ctx = net.encode(random_shift(images[idx], cfg.shift, gen), proprio[idx], words[idx])
        loss = net.loss(ctx, chunks[idx], gen)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        losses.append(loss.item())
        if step % cfg.log_every == 0 or step == cfg.steps:
            print(f"[train diffusion] step {step}/{cfg.steps} loss {np.mean(losses[-cfg.log_every:]):.4f} "
                  f"{time.time() - start:.0f}s", flush=True)
    summary = {"train": asdict(cfg), "episodes": int(data["episodes"]), "frames": len(chunks),
               "final_loss": float(np.mean(losses[-cfg.log_every:])), "train_seconds": time.time() - start}
    write_checkpoint(cfg.out, FAMILY, model_cfg.to_dict(), net.state_dict(), summary)
    return summary
