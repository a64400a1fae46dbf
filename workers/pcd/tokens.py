"""PCD for autoregressive action-token policies.

log p* = (1 + α) log p − α log p_masked on the contrasted dims; other dims (the gripper) keep the
base distribution. Greedy argmax, as the reference does.

Logits may hold ``-inf`` (a policy that masks tokens outside its action bins): such tokens are
impossible and never chosen; a token the masked pass rules out but the original does not gets an
infinite contrast score. Only NaN and ``+inf`` in the original pass are errors.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from workers.pcd.config import TokenContrastConfig
from workers.pcd.contrast import contrast


def log_softmax(logits: np.ndarray) -> np.ndarray:
    logits = np.asarray(logits, dtype=np.float64)
    top = np.max(logits, axis=-1, keepdims=True)
    shifted = logits - np.where(np.isfinite(top), top, 0.0)
    with np.errstate(divide="ignore"):
        return shifted - np.log(np.sum(np.exp(shifted), axis=-1, keepdims=True))


def _usable(logits: np.ndarray) -> bool:
    """No NaN, no +inf, and at least one possible token (-inf entries are allowed)."""
    return not (np.isnan(logits).any() or np.isposinf(logits).any() or np.isneginf(logits).all())


def contrast_scores(logits: np.ndarray, logits_masked: np.ndarray | None, dim: int,
                    cfg: TokenContrastConfig) -> tuple[np.ndarray, bool]:
    """Scores over the bins of one action dim (the chosen token is their argmax), and whether a safeguard
    replaced the contrast by the base distribution (a masked pass that is not finite)."""
    base = np.asarray(logits, dtype=np.float64)
    if not cfg.contrasts or logits_masked is None or dim not in cfg.contrast_dims:
        return base, False
    masked = np.asarray(logits_masked, dtype=np.float64)
    if not cfg.safe:  # the reference: raw scores, no cutoff, whatever comes out
        with np.errstate(invalid="ignore"):
            return contrast(base, masked, cfg.alpha), False
    if not _usable(base):
        raise ValueError(f"policy logits for action dim {dim} are NaN, +inf or all -inf")
    if not _usable(masked):
        return base, True  # a broken masked forward never steers the action
    logp, logp_m = log_softmax(base), log_softmax(masked)
    with np.errstate(invalid="ignore"):
        scores = contrast(logp, logp_m, cfg.alpha)
    scores = np.where(np.isneginf(logp), -np.inf, np.where(np.isneginf(logp_m), np.inf, scores))
    if cfg.plausibility > 0:
        scores = np.where(logp >= np.log(cfg.plausibility) + logp.max(), scores, -np.inf)
    return scores, False


def pick_token(scores: np.ndarray, base_logits: np.ndarray, rtol: float = 1e-9) -> int:
    """Argmax of the scores; near-ties (float rounding of the contrast) go to the base's favourite,
    so identical original and masked distributions give exactly the base token."""
    top = np.max(scores)
    near = scores == top if not np.isfinite(top) else scores >= top - rtol * (1.0 + abs(top))
    return int(np.argmax(np.where(near, np.asarray(base_logits, dtype=np.float64), -np.inf)))


# What decided a token instead of the contrast (a trial's ``pcd_fallback_by`` counts steps by it)
FALLBACK_REASONS = ("masked_nonfinite", "near_tie")


def choose_token_why(logits: np.ndarray, logits_masked: np.ndarray | None, dim: int,
                     cfg: TokenContrastConfig) -> tuple[int, str | None]:
    """The token for one dim, and which safeguard decided it (None: the contrast did): ``masked_nonfinite``
    (the contrast is undefined there, so the base token is used) or ``near_tie`` (sent to the base's pick)."""
    scores, fell_back = contrast_scores(logits, logits_masked, dim, cfg)
    if not cfg.safe:
        return int(np.argmax(scores)), None
    token = pick_token(scores, logits)
    return token, "masked_nonfinite" if fell_back else "near_tie" if token != int(np.argmax(scores)) else None


def choose_token(logits: np.ndarray, logits_masked: np.ndarray | None, dim: int,
                 cfg: TokenContrastConfig) -> tuple[int, bool]:
    """The token for one dim, and whether a safeguard decided it (``choose_token_why`` says which)."""
    token, why = choose_token_why(logits, logits_masked, dim, cfg)
    return token, why is not None


def decode_tokens(logits: np.ndarray, logits_masked: np.ndarray | None,
                  cfg: TokenContrastConfig) -> np.ndarray:
    """Contrast full per-dim distributions (logits[D, bins]); returns tokens[D]."""
    logits = np.asarray(logits)
    return np.array([choose_token(logits[d], None if logits_masked is None else logits_masked[d], d, cfg)[0]
                     for d in range(logits.shape[0])], dtype=np.int64)


NextLogits = Callable[[np.ndarray], np.ndarray]
"""next_logits(prefixes[B, d]) -> logits[B, bins] for action dim d; row 0 original, row 1 masked."""


def decode_steps(num_dims: int, cfg: TokenContrastConfig, with_masked: bool):
    """The dim-by-dim decode of one action as a generator: it yields the prefixes to score
    (int64 [rows, d]: the original row, and the masked row when ``with_masked``), is sent their
    next-token logits [rows, bins], and returns (chosen tokens [D], base greedy tokens [D], fallbacks),
    ``fallbacks`` the number of dims where a safeguard changed the token.

    What each row is conditioned on follows ``cfg.prefix`` (see TokenContrastConfig): "independent"
    (the reference) feeds each decode its own argmax, "chosen" feeds both the chosen tokens, "mixed"
    the original the chosen and the masked its own. As a generator, many decodes can share one policy
    call per dim.
    """
    chosen: list[int] = []
    greedy: list[int] = []  # the original decode's own argmax tokens
    masked_own: list[int] = []
    reasons: list[str] = []
    for d in range(num_dims):
        if with_masked:
            orig_prefix = greedy if cfg.prefix == "independent" else chosen
            masked_prefix = chosen if cfg.prefix == "chosen" else masked_own
            logits = yield np.array([orig_prefix, masked_prefix], dtype=np.int64).reshape(2, d)
            orig, masked = logits[0], logits[1]
            masked_own.append(int(np.argmax(masked)))
        else:
            orig, masked = (yield np.array([chosen], dtype=np.int64).reshape(1, d))[0], None
        greedy.append(int(np.argmax(orig)))
        token, why = choose_token_why(orig, masked, d, cfg)
        chosen.append(token)
        if why is not None:
            reasons.append(why)
    return np.array(chosen, dtype=np.int64), np.array(greedy, dtype=np.int64), reasons


def decode_autoregressive(next_logits: NextLogits, num_dims: int, cfg: TokenContrastConfig,
                          with_masked: bool) -> tuple[np.ndarray, np.ndarray]:
    """Dim-by-dim decode of one action. Returns (chosen tokens[D], base greedy tokens[D]).
    With ``with_masked`` each call scores the original and the masked observation in one batch of 2."""
    return decode_lockstep([decode_steps(num_dims, cfg, with_masked)], next_logits)[0][:2]


def decode_lockstep(decodes: list, next_logits: NextLogits) -> list[tuple]:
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
