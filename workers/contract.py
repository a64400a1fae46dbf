"""The policy contract, in one neutral module that the policy families (workers/policies/) and the policy
server and client (workers/remote/) both import, and neither owns:

- the two black-box contracts PCD needs: ``TokenPolicy`` (action tokens, contrasted per bin) and
  ``SamplePolicy`` (N sampled action chunks, contrasted by KDE-PM), and ``is_token_policy``, the one test of
  which a policy meets;
- the token contract's action encoding: uniform bins over [-1, 1];
- the wire protocol's request keys (openpi's, plus this project's ``pcd/`` extension, ``PCD_PROTOCOL``).

The message encoding itself (msgpack with arrays) is ``workers.remote.wire``: plain data, no policy in it.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from workers.simulators.base import Observation

# openpi's request keys
IMAGE_KEY, STATE_KEY, PROMPT_KEY = "observation/image", "observation/state", "prompt"
# the pcd/ extension (metadata "pcd_protocol" >= PCD_PROTOCOL): batched images, paired samples, token prefixes
PCD_PROTOCOL = 1
BATCH_KEY, STEP_KEY, RESIZE_KEY = "pcd/batch", "pcd/step", "pcd/resize"
NUM_SAMPLES_KEY, SEED_KEY, PREFIX_KEY = "pcd/num_samples", "pcd/seed", "pcd/prefix"
# a policy that reads a window of observations (metadata "observation_window" W > 1): each row's W - 1 earlier
# views, oldest first (uint8 [B, W-1, H, W, 3] and float [B, W-1, P])
HISTORY_KEY, HISTORY_STATE_KEY = "pcd/history", "pcd/history_state"


@runtime_checkable
class TokenPolicy(Protocol):
    """Autoregressive action-token policies (OpenVLA-style): what ``PCDTokenAgent`` needs. Local token
    policies also have ``action_distribution(obs_batch, instruction) -> probs [B, D, bins]`` (each dim
    greedily conditioned on the dims before it), which the reliance check and the server read."""

    num_dims: int
    num_bins: int

    def session(self, obs_batch: list[Observation], instruction: str):
        """Encode the images once; return next_logits(prefix [B, d]) -> logits [B, bins] for dim d."""

    def tokens_to_action(self, tokens: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class SamplePolicy(Protocol):
    """Policies that sample action chunks (diffusion, flow, a served π0): what ``PCDSampleAgent`` needs."""

    def sample_actions(self, obs_batch: list[Observation], instruction: str, n: int, seed: int) -> np.ndarray:
        """[B, n, horizon, action_dim]: n seeded samples per observation, the same noises for every row."""


def is_token_policy(policy) -> bool:
    """The one test of which contract a policy meets (a served policy meets the token one only when its
    server advertises bins)."""
    return isinstance(policy, TokenPolicy)


def action_to_tokens(actions: np.ndarray, num_bins: int) -> np.ndarray:
    """Uniform bins over [-1, 1]: bin i covers [-1 + 2i/n, -1 + 2(i+1)/n)."""
    idx = np.floor((np.clip(actions, -1, 1) + 1) / 2 * num_bins).astype(np.int64)
    return np.clip(idx, 0, num_bins - 1)


def tokens_to_values(tokens: np.ndarray, num_bins: int) -> np.ndarray:
    """Each bin's centre."""
    return -1 + (np.asarray(tokens) + 0.5) * 2 / num_bins
