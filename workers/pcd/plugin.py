"""PCD as a plugin around any token policy that meets the black-box contract.

Use it in your own control loop (a real robot's, say):

    agent = PCDTokenAgent(policy)                       # policy: encode-once session + tokens_to_action
    cfg = TokenContrastConfig(alpha=0.8)
    action, info = agent.act(obs, masked_obs, instruction, cfg)   # masked_obs=None -> base action
"""

from __future__ import annotations

import time

import numpy as np

from workers.pcd.config import TokenContrastConfig
from workers.pcd.tokens import decode_autoregressive


class PCDTokenAgent:
    def __init__(self, policy):
        self.policy = policy

    def act(self, obs, masked_obs, instruction: str, cfg: TokenContrastConfig) -> tuple[np.ndarray, dict]:
        """One decision. Original and masked observations go through the policy in one batch of 2;
        with ``masked_obs=None`` (base method, or a failed mask) it is the base policy's action."""
        return self.act_many([(obs, masked_obs, instruction, cfg)])[0]

    def act_many(self, requests: list[tuple]) -> list[tuple[np.ndarray, dict]]:
        """Several callers' decisions (each ``(obs, masked_obs, instruction, cfg)``) with every image
        encoded in one pass; results equal ``act`` on each request alone (when the policy has
        ``sessions``; otherwise one session per request)."""
        t0 = time.perf_counter()
        batches = [([obs, masked] if _contrasts(masked, cfg) else [obs], instr)
                   for obs, masked, instr, cfg in requests]
        if hasattr(self.policy, "sessions"):
            sessions = self.policy.sessions(batches)
        else:
            sessions = [self.policy.session(batch, instr) for batch, instr in batches]
        out = []
        for (_, masked, _, cfg), next_logits in zip(requests, sessions, strict=True):
            tokens, base_tokens = decode_autoregressive(next_logits, self.policy.num_dims, cfg, _contrasts(masked, cfg))
            out.append((self.policy.tokens_to_action(tokens), {"changed_dims": int((tokens != base_tokens).sum())}))
        ms = 1e3 * (time.perf_counter() - t0)
        for _, info in out:
            info["policy_ms"] = ms
        return out


def _contrasts(masked_obs, cfg) -> bool:
    return masked_obs is not None and cfg.alpha > 0
