"""PCD for autoregressive action-token policies.

log p* = (1 + α) log p − α log p_masked on the contrasted dims; other dims (the gripper) keep the
base distribution. Greedy argmax, as the reference does.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from workers.pcd.config import TokenContrastConfig


def log_softmax(logits: np.ndarray) -> np.ndarray:
    logits = np.asarray(logits, dtype=np.float64)
    top = np.max(logits, axis=-1, keepdims=True)
    shifted = logits - np.where(np.isfinite(top), top, 0.0)
    return shifted - np.log(np.sum(np.exp(shifted), axis=-1, keepdims=True))


def contrast_scores(logits: np.ndarray, logits_masked: np.ndarray | None, dim: int,
                    cfg: TokenContrastConfig) -> np.ndarray:
    """Scores over the bins of one action dim; the chosen token is their argmax."""
    base = np.asarray(logits, dtype=np.float64)
    if cfg.alpha == 0 or logits_masked is None or dim not in cfg.contrast_dims:
        return base
    if not cfg.safe:  # the reference: raw logits, no cutoff, whatever comes out
        return (1 + cfg.alpha) * base - cfg.alpha * np.asarray(logits_masked, dtype=np.float64)
    logp = log_softmax(base)
    if not np.all(np.isfinite(logp)):
        raise ValueError(f"policy logits for action dim {dim} are not finite")
    logp_m = log_softmax(logits_masked)
    if not np.all(np.isfinite(logp_m)):
        return base  # a broken masked forward never steers the action
    scores = (1 + cfg.alpha) * logp - cfg.alpha * logp_m
    if cfg.plausibility > 0:
        scores = np.where(logp >= np.log(cfg.plausibility) + logp.max(), scores, -np.inf)
    return scores


def pick_token(scores: np.ndarray, base_logits: np.ndarray, rtol: float = 1e-9) -> int:
    """Argmax of the scores; near-ties (float rounding of the contrast) go to the base's favourite,
    so identical original and masked distributions give exactly the base token."""
    top = np.max(scores)
    if not np.isfinite(top):
        return int(np.argmax(scores))
    near = scores >= top - rtol * (1.0 + abs(top))
    return int(np.argmax(np.where(near, np.asarray(base_logits, dtype=np.float64), -np.inf)))


def choose_token(logits: np.ndarray, logits_masked: np.ndarray | None, dim: int,
                 cfg: TokenContrastConfig) -> int:
    scores = contrast_scores(logits, logits_masked, dim, cfg)
    return pick_token(scores, logits) if cfg.safe else int(np.argmax(scores))


def decode_tokens(logits: np.ndarray, logits_masked: np.ndarray | None,
                  cfg: TokenContrastConfig) -> np.ndarray:
    """Contrast full per-dim distributions (logits[D, bins]); returns tokens[D]."""
    logits = np.asarray(logits)
    return np.array([choose_token(logits[d], None if logits_masked is None else logits_masked[d], d, cfg)
                     for d in range(logits.shape[0])], dtype=np.int64)


NextLogits = Callable[[np.ndarray], np.ndarray]
"""next_logits(prefixes[B, d]) -> logits[B, bins] for action dim d; row 0 original, row 1 masked."""


def decode_steps(num_dims: int, cfg: TokenContrastConfig, with_masked: bool):
    """The dim-by-dim decode of one action as a generator: it yields the prefixes to score
    (int64 [rows, d]: the original row, and the masked row when ``with_masked``), is sent their
    next-token logits [rows, bins], and returns (chosen tokens [D], base greedy tokens [D]).

    The masked row is conditioned on its own greedy prefix (cfg.masked_prefix = "own", the reference)
    or on the chosen one ("chosen"). As a generator, many decodes can share one policy call per dim.
    """
    chosen: list[int] = []
    masked_own: list[int] = []
    base_greedy: list[int] = []
    for d in range(num_dims):
        if with_masked:
            other = masked_own if cfg.masked_prefix == "own" else chosen
            logits = yield np.array([chosen, other], dtype=np.int64).reshape(2, d)
            orig, masked = logits[0], logits[1]
            masked_own.append(int(np.argmax(masked)))
        else:
            orig, masked = (yield np.array([chosen], dtype=np.int64).reshape(1, d))[0], None
        base_greedy.append(int(np.argmax(orig)))
        chosen.append(choose_token(orig, masked, d, cfg))
    return np.array(chosen, dtype=np.int64), np.array(base_greedy, dtype=np.int64)


def decode_autoregressive(next_logits: NextLogits, num_dims: int, cfg: TokenContrastConfig,
                          with_masked: bool) -> tuple[np.ndarray, np.ndarray]:
    """Dim-by-dim decode of one action. Returns (chosen tokens[D], base greedy tokens[D]).
    With ``with_masked`` each call scores the original and the masked observation in one batch of 2."""
    return decode_lockstep([decode_steps(num_dims, cfg, with_masked)], next_logits)[0]


def decode_lockstep(decodes: list, next_logits: NextLogits) -> list[tuple[np.ndarray, np.ndarray]]:
    """Run several ``decode_steps`` generators of the same length together: one ``next_logits`` call per
    dim scores every decode's rows (stacked in order); each gets its own slice of the logits back."""
    prefixes = [next(g) for g in decodes]
    results: list = [None] * len(decodes)
    while prefixes:
        logits = next_logits(np.concatenate(prefixes, axis=0))
        at, still = 0, []
        for i, prefix in enumerate(prefixes):
            try:
                still.append(decodes[i].send(logits[at:at + len(prefix)]))
            except StopIteration as done:
                results[i] = done.value
            at += len(prefix)
        if len(still) not in (0, len(prefixes)):
            raise ValueError("decode_lockstep needs decodes of the same number of dims")
        prefixes = still
    return results
