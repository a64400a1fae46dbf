"""PCD (KDE-PM) and the CFG baseline around a policy that meets the sample contract.

    agent = PCDSampleAgent(policy)
    action, info = agent.act(obs, masked_obs, instruction, SampleDecoding(kde=KDEConfig(alpha=1.0)))

Per step: N samples for the original and N for the masked image in ONE call (a batch of 2N, each
image encoded once), KDE-PM over them, and the first action of the chosen chunk is executed.
With ``masked_obs=None`` or alpha = 0 it is the base policy (the KDE mode of its own N samples).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from workers.pcd.config import KDEConfig
from workers.pcd.kde import base_action, decode_samples


@dataclass(frozen=True)
class SampleDecoding:
    """``cfg_weight`` > 0 selects the CFG baseline instead of PCD: guidance w from sampling step
    ``cfg_start`` on, the masked image as the unconditional. ``seed``: the trial's seed; each step
    draws its noise from (seed, step), so episodes are reproducible."""

    kde: KDEConfig = field(default_factory=KDEConfig)
    num_samples: int = 24
    cfg_weight: float = 0.0
    cfg_start: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.num_samples < 2:
            raise ValueError(f"num_samples must be >= 2 (KDE needs a spread), got {self.num_samples}")
        if self.cfg_weight < 0 or self.cfg_start < 0:
            raise ValueError("cfg_weight and cfg_start must be >= 0")


class PCDSampleAgent:
    def __init__(self, policy):
        self.policy = policy

    def act(self, obs, masked_obs, instruction: str, dec: SampleDecoding) -> tuple[np.ndarray, dict]:
        t0 = time.perf_counter()
        seed = dec.seed * 100_003 + obs.step
        n = dec.num_samples
        if dec.cfg_weight > 0 and masked_obs is not None:
            x = self.policy.sample_guided(obs, masked_obs, instruction, n, seed, dec.cfg_weight, dec.cfg_start)
            chunk = base_action(x, dec.kde)
        elif masked_obs is not None and dec.kde.alpha > 0:
            both = self.policy.sample_actions([obs, masked_obs], instruction, n, seed)
            chunk = decode_samples(both[0], both[1], dec.kde)
        else:
            chunk = base_action(self.policy.sample_actions([obs], instruction, n, seed)[0], dec.kde)
        action = np.clip(chunk[0], -1.0, 1.0).astype(np.float32)
        return action, {"policy_ms": 1e3 * (time.perf_counter() - t0)}
