"""PCD (KDE-PM) and the CFG baseline around a policy that meets the sample contract.

    agent = PCDSampleAgent(policy)
    action, info = agent.act(obs, masked_obs, instruction, SampleDecoding(kde=KDEConfig(alpha=1.0)))

Per decision: N samples for the original and N for the masked image in ONE call (a batch of 2N, each
image encoded once), KDE-PM over them, and the first ``chunk_execution`` actions of the chosen chunk are
executed: the first now, the rest (``info["planned"]``, with their own infos) open loop on the following steps
by the rollout, as LeRobot runs a chunk (1, the default: a decision every step).
With ``masked_obs=None`` or alpha = 0 it is the base policy (the KDE mode of its own N samples).
``info["changed_dims"]``: the action dims where PCD's pick differs from that base pick of the same
samples (0 for the base and for CFG, which has no paired base samples); ``info["base_action"]``: that base
pick (the KDE mode of the original samples); ``info["fallback_reason"]``: which safeguard changed the pick
(workers.pcd.kde.FALLBACK_REASONS), None where none did.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from workers.pcd.config import KDEConfig
from workers.pcd.kde import base_action, decide
from workers.policies.base import SampleRequest


@dataclass(frozen=True)
class SampleDecoding:
    """``cfg_weight`` > 0 selects the CFG baseline instead of PCD: guidance w from sampling step
    ``cfg_start`` on, the masked image as the unconditional. ``seed``: the trial's seed; each step
    draws its noise from (seed, step), so episodes are reproducible. ``chunk_execution``: the actions of each
    decided chunk that run before the next decision (at most the policy's horizon)."""

    kde: KDEConfig = field(default_factory=KDEConfig)
    num_samples: int = 24
    cfg_weight: float = 0.0
    cfg_start: int = 0
    seed: int = 0
    chunk_execution: int = 1

    def __post_init__(self) -> None:
        if self.num_samples < 1 or (self.num_samples < 2 and (self.kde.contrasts or self.cfg_weight > 0)):
            raise ValueError(f"num_samples must be >= 2 for PCD and CFG (KDE needs a spread), >= 1 for the base; got "
                             f"{self.num_samples}")
        if self.cfg_weight < 0 or self.cfg_start < 0:
            raise ValueError("cfg_weight and cfg_start must be >= 0")
        if self.chunk_execution < 1:
            raise ValueError(f"chunk_execution must be >= 1, got {self.chunk_execution}")


class PCDSampleAgent:
    def __init__(self, policy):
        self.policy = policy
        # observations a decision reads (obs.history holds the earlier ones; workers.rollout fills it)
        self.observation_window = int(getattr(policy, "observation_window", 1))

    def act(self, obs, masked_obs, instruction: str, dec: SampleDecoding) -> tuple[np.ndarray, dict]:
        return self.act_many([(obs, masked_obs, instruction, dec)])[0]

    def act_many(self, requests: list[tuple]) -> list[tuple[np.ndarray, dict]]:
        """Several callers' decisions (each ``(obs, masked_obs, instruction, decoding)``). PCD and base
        requests share one ``sample_many`` call (every image encoded once, all noises in one batch);
        CFG requests run the guided sampler one by one. Equal to ``act`` on each request alone."""
        t0 = time.perf_counter()
        sampled, guided = [], {}
        for i, (obs, masked, instr, dec) in enumerate(requests):
            seed = dec.seed * 100_003 + obs.step
            if dec.cfg_weight > 0 and masked is not None:
                guided[i] = self.policy.sample_guided(obs, masked, instr, dec.num_samples, seed,
                                                      dec.cfg_weight, dec.cfg_start)
            else:
                batch = [obs, masked] if masked is not None and dec.kde.contrasts else [obs]
                sampled.append((i, SampleRequest(batch, instr, dec.num_samples, seed)))
        samples = self._sample_many([r for _, r in sampled]) if sampled else []
        # Only the executed steps are decoded: every element is decoded on its own, so they get the same actions
        # as decoding the whole chunk (at a fraction of the cost).
        chunks = {i: base_action(_executed(x, requests[i][3]), requests[i][3].kde) for i, x in guided.items()}
        reason: dict[int, str | None] = dict.fromkeys(range(len(requests)))
        bases: dict[int, np.ndarray] = {}  # CFG has no base pick of the same samples
        for (i, req), x in zip(sampled, samples, strict=True):
            dec = requests[i][3]
            if len(req.obs_batch) == 2:  # PCD
                decision = decide(_executed(x[0], dec), _executed(x[1], dec), dec.kde)
                chunks[i], bases[i], reason[i] = decision.action, decision.base, decision.reason
            else:
                chunks[i] = bases[i] = base_action(_executed(x[0], dec), dec.kde)
        ms = 1e3 * (time.perf_counter() - t0)
        out = []
        for i in range(len(requests)):
            steps = [{"policy_ms": 0.0, "changed_dims": 0 if i not in bases else int((c != b).sum()),
                      "pcd_fallback": int(bool(reason[i])), "fallback_reason": reason[i],
                      "base_action": _clipped(b) if i in bases else None}
                     for c, b in zip(chunks[i], bases.get(i, chunks[i]), strict=True)]
            steps[0]["policy_ms"] = ms
            actions = [_clipped(c) for c in chunks[i]]
            if len(actions) > 1:  # the rest of the chunk, open loop (the rollout runs them)
                steps[0]["planned"] = list(zip(actions[1:], steps[1:], strict=True))
            out.append((actions[0], steps[0]))
        return out

    def _sample_many(self, requests: list[SampleRequest]) -> list[np.ndarray]:
        if hasattr(self.policy, "sample_many"):
            return self.policy.sample_many(requests)
        return [self.policy.sample_actions(r.obs_batch, r.instruction, r.n, r.seed) for r in requests]


def _executed(x: np.ndarray, dec: SampleDecoding) -> np.ndarray:
    """The executed steps of sampled chunks [N, H, D]: the first ``chunk_execution``."""
    if dec.chunk_execution > x.shape[1]:
        raise ValueError(f"chunk_execution {dec.chunk_execution} exceeds the policy's chunk of {x.shape[1]} actions")
    return x[:, :dec.chunk_execution]


def _clipped(action: np.ndarray) -> np.ndarray:
    """An executed action, clipped to the action box."""
    return np.clip(action, -1.0, 1.0).astype(np.float32)
