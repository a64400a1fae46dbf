"""The default preset's KDE-PM, laid out for speed (the arithmetic is kde.py's; this file only orders it).

One row per action element ([E = T*D, N], samples contiguous), so every reduction runs along a
contiguous axis and the whole decision is a few dozen array calls on arrays of a few thousand values:
- the self-KDE's kernel matrix is symmetric with a unit diagonal, so only its upper triangle is
  exponentiated: the pair differences come by index (one subtraction each) and a matrix product adds
  each pair's kernel to both of its samples' sums;
- the masked KDE is evaluated only on the rows that PCD contrasts (not the gripper's), one broadcast [R, N, M];
- the kernels' exp runs through torch, whose float64 exp is vectorised where numpy's is not here;
- no max is subtracted for p_masked: a kernel sum that underflows to 0 lies far below the epsilon
  floor anyway, and whenever the floor acts the caller re-derives the floor-free pick to count it.
``benchmarks/kde_pm.py`` times it against a plain torch implementation of the authors' algorithm and
checks that both choose the same actions.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from workers.pcd.contrast import contrast

_LOG_NORM = np.log(np.sqrt(2 * np.pi))
_TINY = np.finfo(np.float64).tiny
_TORCH_FROM = 4096  # kernels: below this many, numpy's three calls cost less than torch's dispatch


@functools.cache
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For the sample pairs i < j: i and j, and the incidence matrix [pairs, N] (1 at i and at j)."""
    first, second = np.triu_indices(n, 1)
    at = np.arange(len(first))
    incidence = np.zeros((len(first), n))
    incidence[at, first], incidence[at, second] = 1.0, 1.0
    return first, second, incidence


@functools.cache
def contrasted_rows(dims: tuple[int, ...], t: int, d: int) -> np.ndarray:
    """Which rows (element t * D + d) PCD contrasts."""
    per_step = np.zeros(d, bool)
    per_step[[k for k in dims if k < d]] = True
    return np.tile(per_step, t)


def row_bandwidths(rows: np.ndarray, factor: float, ddof: int) -> np.ndarray:
    """Silverman's rule per row of [R, N]: factor · 1.06 · std(ddof) · N^(-1/5)."""
    n = rows.shape[1]
    dev = rows - np.add.reduce(rows, axis=1, keepdims=True) * (1.0 / n)
    dev *= dev
    return np.sqrt(np.add.reduce(dev, axis=1)) * (factor * 1.06 * n ** (-0.2) / math.sqrt(n - ddof))


def _gaussian_(z: np.ndarray) -> np.ndarray:
    """z <- exp(-z^2) in place, through torch's vectorised float64 exp (about twice numpy's here, where numpy has
    no AVX-512: BENCHMARKS.md, "KDE-PM per call, whole chunks"); the numpy buffer is shared, not copied."""
    if z.size < _TORCH_FROM:
        np.square(z, out=z)
        np.negative(z, out=z)
        return np.exp(z, out=z)
    import torch  # lazy, for start-up time: a CLI that only reads configs or stores never loads torch (~3 s)

    torch.from_numpy(z).square_().neg_().exp_()
    return z


def self_log_kde(xt: np.ndarray, h: np.ndarray) -> np.ndarray:
    """log p of each row's KDE at its own samples: xt [E, N], h [E] (> 0) -> [E, N]."""
    n = xt.shape[1]
    first, second, incidence = _pairs(n)
    scaled = xt * (np.sqrt(0.5) / h)[:, None]
    z = scaled[:, first] - scaled[:, second]  # the scaled pair differences
    sums = _gaussian_(z) @ incidence
    sums += 1.0  # the diagonal: exp(0)
    return np.log(sums) - (np.log(h * n) + _LOG_NORM)[:, None]


def cross_log_kde(xt: np.ndarray, mt: np.ndarray, hm: np.ndarray) -> np.ndarray:
    """log p_masked at the original samples: xt [R, N], mt [R, M], hm [R] (> 0) -> [R, N], with sums that
    underflow floored at the smallest normal double (far below any epsilon floor)."""
    scale = (np.sqrt(0.5) / hm)[:, None]
    z = (xt * scale)[:, :, None] - (mt * scale)[:, None, :]
    sums = _gaussian_(z) @ np.ones(mt.shape[1])  # a matrix-vector product sums rows of 24 faster than .sum
    return np.log(np.fmax(sums, _TINY)) - (np.log(hm * mt.shape[1]) + _LOG_NORM)[:, None]


def stable_cross_log_kde(xt: np.ndarray, mt: np.ndarray, hm: np.ndarray) -> np.ndarray:
    """``cross_log_kde`` with the largest kernel term factored out, so no sum underflows (slower)."""
    scale = (np.sqrt(0.5) / hm)[:, None]
    z = (xt * scale)[:, :, None] - (mt * scale)[:, None, :]
    e = -(z * z)
    top = e.max(axis=2)
    return top + np.log(np.exp(e - top[:, :, None]).sum(axis=2)) - (np.log(hm * mt.shape[1]) + _LOG_NORM)[:, None]


class Decision:
    """Base and contrasted picks from one KDE of the original samples. x, x_masked: [N, T, D] finite.
    ``bandwidth_floored`` / ``eps_floored``: a floor may have changed the pick (the caller checks).
    ``eps=None``: no epsilon floor (the ``exact`` preset): log p_masked is computed stably, so it never
    underflows, and p* is the paper's formula in log space wherever the bandwidths are positive."""

    def __init__(self, x: np.ndarray, x_masked: np.ndarray, alpha: float, factor: float, keep: float,
                 ddof: int, dims: tuple[int, ...], eps: float | None, min_bandwidth: float):
        n, t, d = x.shape
        m, e = x_masked.shape[0], t * d
        both = np.concatenate([x.reshape(n, e), x_masked.reshape(m, e)]).T.copy()  # [E, N + M]
        xt, mt = both[:, :n], both[:, n:]
        if m == n:  # both sample sets' bandwidths in one pass
            h_raw = row_bandwidths(both.reshape(2 * e, n), factor, ddof).reshape(e, 2)
        else:
            h_raw = np.stack([row_bandwidths(xt, factor, ddof), row_bandwidths(mt, factor, ddof)], axis=1)
        h = np.fmax(h_raw, min_bandwidth)  # fmax: a NaN bandwidth becomes the floor too
        contrasted = contrasted_rows(dims, t, d)
        self.logp = logp = self_log_kde(xt, h[:, 0])
        dropped = logp < logp.max(axis=1, keepdims=True) + math.log(keep) if keep > 0 else np.zeros_like(logp, bool)
        # p_masked only on the contrasted rows (the gripper's row never reads it)
        crow = np.flatnonzero(contrasted)
        if eps is None:
            logp_m = stable_cross_log_kde(xt[crow], mt[crow], h[crow, 1])
            floor = -math.inf
        else:
            logp_m = cross_log_kde(xt[crow], mt[crow], h[crow, 1])
            floor = math.log(eps)
        base_idx = np.argmax(logp, axis=1)
        self.base = xt[np.arange(e), base_idx].reshape(t, d)
        self.action = _picked(xt, contrast(logp[crow], np.maximum(logp_m, floor), alpha), dropped, crow,
                              base_idx).reshape(t, d)
        # Cheap flags (a NaN fails >=); the caller's exact check then looks at the picks.
        self.bandwidth_floored = not h_raw.min() >= min_bandwidth
        self.eps_floored = bool(logp_m.min(initial=math.inf) < floor)
        self._kept = (xt, mt, h, dropped, crow, base_idx, alpha)

    def unfloored_action(self) -> np.ndarray:
        """The pick with no epsilon floor on p_masked (log p_masked computed stably): what the default
        preset would choose if the floor did not exist."""
        xt, mt, h, dropped, crow, base_idx, alpha = self._kept
        star = contrast(self.logp[crow], stable_cross_log_kde(xt[crow], mt[crow], h[crow, 1]), alpha)
        return _picked(xt, star, dropped, crow, base_idx).reshape(self.action.shape)


def _picked(xt: np.ndarray, star: np.ndarray, dropped: np.ndarray, crow: np.ndarray,
            base_idx: np.ndarray) -> np.ndarray:
    """Per row of xt [E, N]: on the contrasted rows ``crow``, the kept sample with the largest p* (``star``
    [len(crow), N]; first on ties); elsewhere the base pick."""
    np.putmask(star, dropped[crow], -np.inf)
    idx = base_idx.copy()
    idx[crow] = np.argmax(star, axis=1)
    return xt[np.arange(len(idx)), idx]
