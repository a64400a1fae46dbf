"""`pcd train --family ar|diffusion|flow`: behaviour cloning on recorded demonstrations, one loop for the
three families, LeRobot-style: a family's network says what it learns from each frame
(``training_targets(data)``: action tokens, or chunks of the next actions) and its loss on a batch
(``training_loss(batch, gen, train_cfg)``); seeding, demo loading, augmentation (+-``shift`` pixels of
random translation), AdamW with a one-cycle learning rate, and the checkpoint are this module's.

Reproducible: the seed fixes the weights (torch's global generator) and one seeded generator draws the
batches, the augmentation and each family's noise; one thread count.

    summary = train("diffusion", TrainConfig(demos=".cache/demos/move_near", out="checkpoints/mine"))
"""

from __future__ import annotations

import dataclasses
import importlib
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from workers.policies.base import load_net, read_checkpoint, write_checkpoint
from workers.policies.data import action_scale, load_demos, random_shift
from workers.policies.encoders import pixel_values
from workers.policies.families import FAMILIES, TRAINABLE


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
    sigma_bins: float = 2.0  # the token family's target smoothing, in bins
    shift: int = 4
    log_every: int = 200
    cameras: tuple[str, ...] = ("base_camera",)  # several = a multi-view policy (demos must have the views)
    init: str | None = None  # a checkpoint of the same family to fine-tune (None: fresh weights)
    encoder: str | None = None  # the diffusion family's image encoder, cnn | vit (None: the config's default)
    prediction: str | None = None  # the diffusion family's denoiser target, epsilon | sample (None: default / init's)
    vision_from: str | None = None  # a checkpoint (any family) whose image encoder is copied in and frozen
    # into a SigLIP tower (flow's π0), vision_from's CNN is distilled instead, for this many steps (distill_vision)
    distill_steps: int = 2000


def family_classes(family: str) -> tuple[type, type]:
    """(config class, network class) of a trainable family (workers.policies.families says which are)."""
    if family not in TRAINABLE:
        raise KeyError(f"unknown policy family '{family}' to train (choices: {', '.join(TRAINABLE)})")
    f = FAMILIES[family]
    config = getattr(importlib.import_module(f"{f.package}.configuration"), f.classes[0])
    return config, getattr(importlib.import_module(f"{f.package}.modeling"), f.classes[1])


def train(family: str, cfg: TrainConfig, model_cfg=None) -> dict:
    """Train a ``family`` policy on ``cfg.demos`` and write its checkpoint to ``cfg.out``; ``model_cfg``: the
    network's config (default: the demos' shapes, or ``cfg.init``'s); returns the run's summary."""
    config_cls, net_cls = family_classes(family)
    if cfg.vision_from and cfg.init:
        raise ValueError("vision_from is for fresh weights; a fine-tune (init) keeps its own encoder")
    gen, data = start_training(cfg)
    net = build_net(cfg, data, family, config_cls, net_cls, model_cfg)
    vision = None
    if cfg.vision_from and hasattr(net, "vision_tower"):  # a SigLIP tower: distil the CNN into it
        vision = distill_vision(net, cfg, data["images"], gen)
    elif cfg.vision_from:
        transplant_vision(net, cfg.vision_from)
    net.train()
    targets = net.training_targets(data)
    images, proprio, words = data["images"], data["proprio"], data["words"]

    def batch_loss(idx, gen):
        batch = {"images": random_shift(images[idx], cfg.shift, gen), "proprio": proprio[idx], "words": words[idx],
                 "targets": targets[idx]}
        return net.training_loss(batch, gen, cfg)

    result = fit(net, cfg, len(targets), batch_loss, gen, family)
    summary = {"train": asdict(cfg), "episodes": int(data["episodes"]), "frames": len(targets), **result,
               **({"vision_distill": vision} if vision else {})}
    write_checkpoint(cfg.out, family, net.cfg.to_dict(), net.state_dict(), summary)
    return summary


VISION_PREFIXES = ("encoder.", "vision.", "patch_code.")  # the image encoder's keys (workers.policies.encoders)


def transplant_vision(net: torch.nn.Module, checkpoint: str) -> int:
    """Copy the image encoder of ``checkpoint`` (any family with the same encoder: every family attaches
    it under the same names) into ``net`` and freeze it; the rest of ``net`` trains from fresh weights.
    A vision encoder that already finds the objects, as a pretrained vision tower does for π0 and OpenVLA
    (the sample families trained from scratch on the Bridge scenes ignored the image). Returns the
    number of tensors copied."""
    from workers.policies import checkpoint_family  # the registry imports this module's package

    _, source = read_checkpoint(checkpoint, checkpoint_family(checkpoint))  # either names a missing file
    own = {k: v for k, v in net.state_dict().items() if k.startswith(VISION_PREFIXES)}
    theirs = {k: v for k, v in source.items() if k.startswith(VISION_PREFIXES)}
    if not own:  # (the flow family's π0 tower takes a distilled CNN instead: distill_vision)
        raise ValueError(f"vision_from {checkpoint}: this network ({type(net).__name__}) has no image encoder "
                         f"under {', '.join(VISION_PREFIXES)} to take one")
    if set(own) != set(theirs):
        raise ValueError(f"vision_from {checkpoint}: its image encoder ({len(theirs)} tensors, e.g. "
                         f"{sorted(theirs)[:2]}) is not this network's ({len(own)} tensors, e.g. {sorted(own)[:2]})")
    wrong = [f"{k} {tuple(theirs[k].shape)} vs {tuple(v.shape)}" for k, v in own.items() if theirs[k].shape != v.shape]
    if wrong:
        raise ValueError(f"vision_from {checkpoint}: encoder shapes differ (checkpoint vs this network): "
                         + "; ".join(wrong[:3]))
    net.load_state_dict(theirs, strict=False)
    for name, param in net.named_parameters():
        if name.startswith(VISION_PREFIXES):
            param.requires_grad_(False)
    return len(theirs)


def distill_vision(net: torch.nn.Module, cfg, images: torch.Tensor, gen: torch.Generator) -> dict:
    """Teach ``net``'s SigLIP tower (``net.vision_tower()``, the flow family's π0) what ``cfg.vision_from``'s
    CNN sees, then freeze it: a linear readout of the tower's patch tokens learns to give the CNN's
    spatial-softmax keypoints (where things are) on the demo frames, for ``cfg.distill_steps`` batches; the
    readout is dropped. The transplant's counterpart for a network whose tower cannot take the CNN's weights
    (the flow policy trained from scratch on the Bridge scenes ignored the image, as the diffusion policy
    did before it took the CNN). Returns the distillation's loss and the share of the keypoints' variance it
    explains on frames it never trained on (``HELD_OUT``, or a fifth of a smaller set)."""
    from workers.policies import checkpoint_family  # the registry imports this module's package

    family = checkpoint_family(cfg.vision_from)
    teacher = load_net(cfg.vision_from, family, *family_classes(family)) if family in TRAINABLE else None
    if teacher is None or not hasattr(teacher, "encoder"):
        raise ValueError(f"vision_from {cfg.vision_from}: a SigLIP tower is distilled from a CNN image encoder "
                         f"(the ar or diffusion family's `encoder.`); this checkpoint ({family}) has none")
    encoder, tower = teacher.encoder.eval().requires_grad_(False), net.vision_tower()
    frames = images.reshape(-1, *images.shape[-3:])  # every view's frames (a view): one tower for all views
    if len(frames) < 2:
        raise ValueError(f"distilling the image encoder needs 2 demo frames or more, got {len(frames)}")
    held = torch.linspace(0, len(frames) - 1, min(HELD_OUT, len(frames) // 5 or 1)).long()  # over every task
    train_idx = torch.from_numpy(np.setdiff1d(np.arange(len(frames)), held.numpy()))

    with torch.no_grad():
        tokens = tower(pixel_values=pixel_values(frames[:1])).last_hidden_state.numel()
    student = nn.ModuleDict({"tower": tower, "readout": nn.Linear(tokens, encoder(pixel_values(frames[:1])).shape[1])})

    def predict(x):
        return student["readout"](tower(pixel_values=pixel_values(x)).last_hidden_state.flatten(1))

    def batch_loss(idx, gen):
        x = random_shift(frames[train_idx[idx]], cfg.shift, gen)
        with torch.no_grad():
            target = encoder(pixel_values(x))
        return F.mse_loss(predict(x), target)

    tower.train()
    result = fit(student, dataclasses.replace(cfg, steps=cfg.distill_steps), len(train_idx), batch_loss, gen,
                 "vision distill")
    tower.eval()
    with torch.no_grad():
        target = encoder(pixel_values(frames[held]))
        explained = 1.0 - float(F.mse_loss(predict(frames[held]), target) / target.var(0).mean())
    tower.requires_grad_(False)
    print(f"[train vision distill] {explained:.1%} of {cfg.vision_from}'s keypoint variance explained on "
          f"{len(held)} held-out frames; tower frozen", flush=True)
    return {"from": cfg.vision_from, "loss": result["final_loss"], "explained_held_out": explained,
            "seconds": result["train_seconds"]}


HELD_OUT = 256  # demo frames, evenly spaced, kept out of the distillation to measure it


def start_training(cfg) -> tuple[torch.Generator, dict]:
    """Seed everything, load the demos, and return (generator, data) with ``images`` uint8,
    ``proprio`` float32 and ``words`` int64 as tensors (the rest of ``data`` stays NumPy)."""
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)
    data = load_demos(cfg.demos, tuple(cfg.cameras))
    data["images"] = torch.from_numpy(data["images"])
    data["proprio"] = torch.from_numpy(data["proprio"].astype(np.float32))
    data["words"] = torch.from_numpy(data["words"])
    return gen, data


def shape_of(data: dict, cfg) -> dict:
    """The model-config fields the demos decide: image size, proprio size, the views."""
    return {"image_size": int(data["images"].shape[-2]), "proprio_dim": int(data["proprio"].shape[1]),
            "cameras": tuple(cfg.cameras)}


def build_net(cfg, data: dict, family: str, config_cls, net_cls, model_cfg=None):
    """The network to train: fresh from ``model_cfg`` (default: the demos' shapes), or, with
    ``cfg.init``, warm-started from that checkpoint of the same family (its config and weights; the
    demos must have its image size, proprio size and views). Fine-tuning a policy that already reads
    the objects is how the cue study's attempt 8 moves it onto scenes where the cue matters."""
    fields = {f.name for f in dataclasses.fields(config_cls)}
    encoder = getattr(cfg, "encoder", None)
    if encoder and "encoder" not in fields:
        raise ValueError(f"the {family} family has one image encoder; an encoder choice ({encoder!r}) is for "
                         "the diffusion family")
    prediction = getattr(cfg, "prediction", None)
    if prediction and "prediction" not in fields:
        raise ValueError(f"a denoiser target ({prediction!r}) is a diffusion family choice, not the {family} family's")
    chosen = {k: v for k, v in (("encoder", encoder), ("prediction", prediction)) if v}
    if model_cfg is not None and chosen:
        raise ValueError(f"give either a model config or the choices {sorted(chosen)}, not both (the model config "
                         "sets them)")
    if not cfg.init:
        net_cfg = model_cfg or config_cls(**shape_of(data, cfg), **chosen)
        if "action_scale" in fields and net_cfg.action_scale is None:  # sample families learn in [-1, 1]
            net_cfg = dataclasses.replace(net_cfg, action_scale=action_scale(data["actions"]))
        return net_cls(net_cfg)
    if model_cfg is not None:
        raise ValueError("give either a model config or a checkpoint to start from (init), not both")
    if encoder:
        raise ValueError(f"a fine-tune keeps its checkpoint's encoder; drop the encoder choice ({encoder!r}) or init")
    net = load_net(cfg.init, family, config_cls, net_cls)
    if prediction and prediction != net.cfg.prediction:
        # the same weights, the denoiser retrained toward the other target (the cue study's attempt 20)
        state = net.state_dict()
        net = net_cls(dataclasses.replace(net.cfg, prediction=prediction))
        net.load_state_dict(state, strict=True)
    want = shape_of(data, cfg)  # the configs keep cameras as a tuple, as shape_of does
    wrong = {k: (getattr(net.cfg, k), v) for k, v in want.items() if getattr(net.cfg, k) != v}
    if wrong:
        raise ValueError(f"init checkpoint {cfg.init} does not fit these demos: "
                         + ", ".join(f"{k} {a!r} (checkpoint) vs {b!r} (demos)" for k, (a, b) in wrong.items()))
    return net


MIN_ONE_CYCLE_STEPS = 10  # shorter runs (tests, smoke checks) train at a constant learning rate


def fit(net: torch.nn.Module, cfg, num_items: int, batch_loss: Callable, gen: torch.Generator, tag: str) -> dict:
    """AdamW + one-cycle LR (constant below MIN_ONE_CYCLE_STEPS) over ``cfg.steps`` batches of
    ``cfg.batch_size`` random items; ``batch_loss(idx, gen)`` returns the scalar loss of those items.
    Returns loss and time."""
    opt = torch.optim.AdamW([p for p in net.parameters() if p.requires_grad], lr=cfg.lr, weight_decay=cfg.weight_decay)
    if cfg.steps >= MIN_ONE_CYCLE_STEPS:
        sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg.lr, total_steps=cfg.steps,
                                                    pct_start=max(0.05, 2 / cfg.steps))
    else:  # OneCycleLR divides by zero on 2 steps; a smoke run this short gets the constant rate
        sched = torch.optim.lr_scheduler.ConstantLR(opt, factor=1.0, total_iters=0)
    start, losses = time.time(), []
    for step in range(1, cfg.steps + 1):
        idx = torch.randint(0, num_items, (cfg.batch_size,), generator=gen)
        loss = batch_loss(idx, gen)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        losses.append(loss.item())
        if step % cfg.log_every == 0 or step == cfg.steps:
            print(f"[train {tag}] step {step}/{cfg.steps} loss {np.mean(losses[-cfg.log_every:]):.4f} "
                  f"{time.time() - start:.0f}s", flush=True)
    return {"final_loss": float(np.mean(losses[-cfg.log_every:])), "train_seconds": time.time() - start}
