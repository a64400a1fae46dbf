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
        t0 = time.perf_counter()
        with_masked = masked_obs is not None and cfg.alpha > 0
        batch = [obs, masked_obs] if with_masked else [obs]
        next_logits = self.policy.session(batch, instruction)
        tokens, base_tokens = decode_autoregressive(next_logits, self.policy.num_dims, cfg, with_masked)
        action = self.policy.tokens_to_action(tokens)
        return action, {"policy_ms": 1e3 * (time.perf_counter() - t0),
                        "changed_dims": int((tokens != base_tokens).sum())}
