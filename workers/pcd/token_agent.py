"""The token agent: PCD around any token policy that meets the black-box contract (``TokenPolicy``).

Use it in your own control loop (a real robot's, say):

    agent = PCDTokenAgent(policy)                       # policy: encode-once session + tokens_to_action
    cfg = TokenContrastConfig(alpha=0.8)
    action, info = agent.act(obs, masked_obs, instruction, cfg)   # masked_obs=None -> base action

``info``: ``changed_dims`` (dims whose token PCD changed), ``pcd_fallback`` (1 where a safeguard decided a
token) and ``fallback_reason`` (which: workers.pcd.tokens.FALLBACK_REASONS), ``base_action`` (the greedy
decode of the original image alone, the same step's base action), ``policy_ms``.
"""

from __future__ import annotations

import time

import numpy as np

from workers.pcd.config import TokenContrastConfig
from workers.pcd.tokens import decode_lockstep, decode_steps


class PCDTokenAgent:
    def __init__(self, policy):
        self.policy = policy

    def act(self, obs, masked_obs, instruction: str, cfg: TokenContrastConfig) -> tuple[np.ndarray, dict]:
        """One decision. Original and masked observations go through the policy in one batch of 2;
        with ``masked_obs=None`` (base method, or a failed mask) it is the base policy's action."""
        return self.act_many([(obs, masked_obs, instruction, cfg)])[0]

    def act_many(self, requests: list[tuple]) -> list[tuple[np.ndarray, dict]]:
        """Several callers' decisions (each ``(obs, masked_obs, instruction, cfg)``), equal to ``act`` on
        each alone. A policy whose ``session`` takes one instruction per row (``row_instructions``)
        encodes every image in one pass and scores every decode's next dim in one call (lockstep);
        otherwise each request gets its own session."""
        t0 = time.perf_counter()
        decodes = [decode_steps(self.policy.num_dims, cfg, _contrasts(masked, cfg)) for _, masked, _, cfg in requests]
        batches = [[obs, masked] if _contrasts(masked, cfg) else [obs] for obs, masked, _, cfg in requests]
        if getattr(self.policy, "row_instructions", False):
            rows = [o for b in batches for o in b]
            instr = [r[2] for r, b in zip(requests, batches, strict=True) for _ in b]
            results = decode_lockstep(decodes, self.policy.session(rows, instr))
        else:
            results = [decode_lockstep([d], self.policy.session(b, r[2]))[0]
                       for d, b, r in zip(decodes, batches, requests, strict=True)]
        ms = 1e3 * (time.perf_counter() - t0)
        out = []
        for tokens, base, reasons in results:
            action = self.policy.tokens_to_action(tokens)
            base_action = action if np.array_equal(tokens, base) else self.policy.tokens_to_action(base)
            out.append((action, {"changed_dims": int((tokens != base).sum()), "pcd_fallback": int(bool(reasons)),
                                 "fallback_reason": reasons[0] if reasons else None, "base_action": base_action,
                                 "policy_ms": ms}))
        return out


def _contrasts(masked_obs, cfg) -> bool:
    return masked_obs is not None and cfg.contrasts
