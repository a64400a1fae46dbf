"""LeRobot policies: a ``pretrained_model`` folder as ``lerobot-train`` writes it (``config.json`` with a ``type``,
``model.safetensors``, and the ``policy_preprocessor`` / ``policy_postprocessor`` pipelines) loaded through the
lerobot package's own classes.

lerobot 0.4.4 pins torch < 2.11; this project's venv runs torch 2.14. So a LeRobot policy runs in a second venv
(``.venv-lerobot``, made by scripts/setup.sh from requirements/lerobot.txt) behind the policy-server protocol the
project already speaks: ``workers.policies.lerobot.host`` starts ``workers.policies.lerobot.serve`` there and hands
back a ``RemotePolicy`` to it (docs/policies.md, "LeRobot policies"). This module reads a checkpoint's config.json
with the standard library alone, on either side.
"""

from __future__ import annotations

import json
import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path

FAMILY = "lerobot"
# LeRobot policy types whose actions are sampled from noise (diffusion, flow matching): PCD's N samples apply.
SAMPLED_TYPES = ("diffusion", "pi0", "pi05", "smolvla")
# Types that act deterministically at inference (ACT decodes its latent at zero): base only.
DETERMINISTIC_TYPES = ("act",)
READY = "listening on"  # the server's first line of output once it listens: "listening on ws://HOST:PORT"


@dataclass(frozen=True)
class LeRobotInfo:
    """What the orchestrator reads of a LeRobot checkpoint before any model loads."""

    type: str
    n_obs_steps: int
    n_action_steps: int
    image_keys: tuple[str, ...]

    @property
    def sampled(self) -> bool:
        return self.type in SAMPLED_TYPES


def is_lerobot_config(meta: dict) -> bool:
    """A LeRobot policy config (``type`` + ``input_features``) rather than this project's (``family``)."""
    return "family" not in meta and isinstance(meta.get("type"), str) and "input_features" in meta


def lerobot_info(checkpoint: str | Path) -> LeRobotInfo:
    """The type, observation window, executed chunk and cameras of a LeRobot checkpoint's config.json."""
    meta = json.loads((Path(checkpoint) / "config.json").read_text())
    features = meta.get("input_features") or {}
    images = tuple(k for k, v in features.items() if isinstance(v, dict) and v.get("type") == "VISUAL")
    return LeRobotInfo(type=str(meta["type"]), n_obs_steps=int(meta.get("n_obs_steps") or 1),
                       n_action_steps=int(meta.get("n_action_steps") or meta.get("chunk_size") or 1),
                       image_keys=images)


def unsampled_reason(info: LeRobotInfo) -> str | None:
    """Why PCD cannot run on this LeRobot policy (None: it can): PCD contrasts N sampled actions, and a policy
    that acts deterministically at inference has no action distribution to sample. It still runs as base."""
    if info.sampled:
        return None
    return (f"a LeRobot {info.type!r} policy acts deterministically at inference (no action distribution to "
            f"sample), so PCD cannot contrast it: run it with method base (LeRobot types that sample: "
            f"{', '.join(SAMPLED_TYPES)})")


def exit_with(parent: int, every_s: float = 1.0) -> None:
    """Start a watchdog thread that ends this process once ``parent`` is gone (this process re-parented): a
    policy replica that is killed (Ray restarting it, a node going away) leaves no LeRobot server behind it."""
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(every_s)
        os._exit(0)

    threading.Thread(target=watch, daemon=True, name="exit-with-parent").start()
