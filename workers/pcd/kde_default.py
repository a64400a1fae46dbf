"""The default preset's KDE-PM, laid out for speed (the arithmetic is kde.py's; this file only orders it).

One row per action element ([E = T*D, N], samples contiguous), so every reduction runs along a
contiguous axis and the whole decision is a few dozen numpy calls on arrays of a few thousand values:
- the self-KDE's kernel matrix is symmetric with a unit diagonal, so only its upper triangle is
  exponentiated: a matrix product forms the pair differences (exactly: each entry is one subtraction
  plus exact zeros) and another adds each pair's kernel to both of its samples' sums;
- the masked KDE at the original samples is one broadcast [E, N, M];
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


@functools.cache
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """For the sample pairs i < j: the difference matrix [N, pairs] (+1 at i, -1 at j) and the incidence
    matrix [pairs, N] (1 at i and at j)."""
    first, second = np.triu_indices(n, 1)
    at = np.arange(len(first))
    differences = np.zeros((n, len(first)))
    differences[first, at], differences[second, at] = 1.0, -1.0
    incidence = np.zeros((len(first), n))
    incidence[at, first], incidence[at, second] = 1.0, 1.0
    return differences, incidence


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


def self_log_kde(xt: np.ndarray, h: np.ndarray) -> np.ndarray:
    """log p of each row's KDE at its own samples: xt [E, N], h [E] (> 0) -> [E, N]."""
    n = xt.shape[1]
    differences, incidence = _pairs(n)
    z = xt @ differences
    z *= (np.sqrt(0.5) / h)[:, None]
    np.square(z, out=z)
    np.negative(z, out=z)
    np.exp(z, out=z)
    sums = z @ incidence
    sums += 1.0  # the diagonal: exp(0)
    return np.log(sums) - (np.log(h * n) + _LOG_NORM)[:, None]


def cross_log_kde(xt: np.ndarray, mt: np.ndarray, hm: np.ndarray) -> np.ndarray:
    """log p_masked at the original samples: xt [E, N], mt [E, M], hm [E] (> 0) -> [E, N], with sums
    that underflow floored at the smallest normal double (far below any epsilon floor)."""
    z = xt[:, :, None] - mt[:, None, :]
    z *= (np.sqrt(0.5) / hm)[:, None, None]
    np.square(z, out=z)
    np.negative(z, out=z)
    np.exp(z, out=z)
    return np.log(np.fmax(z.sum(axis=2), _TINY)) - (np.log(hm * mt.shape[1]) + _LOG_NORM)[:, None]


def stable_cross_log_kde(xt: np.ndarray, mt: np.ndarray, hm: np.ndarray) -> np.ndarray:
    """``cross_log_kde`` with the largest kernel term factored out, so no sum underflows (slower)."""
    z = (xt[:, :, None] - mt[:, None, :]) * (np.sqrt(0.5) / hm)[:, None, None]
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
        if eps is None:
            self.logp_m = logp_m = stable_cross_log_kde(xt, mt, h[:, 1])
            floor = -math.inf
        else:
            self.logp_m = logp_m = cross_log_kde(xt, mt, h[:, 1])
            floor = math.log(eps)
        dropped = logp < logp.max(axis=1, keepdims=True) + math.log(keep) if keep > 0 else np.zeros_like(logp, bool)
        self.keep = ~dropped
        star = contrast(logp, np.maximum(logp_m, floor), alpha)
        np.putmask(star, dropped, -np.inf)
        rows = np.arange(e)
        base_idx = np.argmax(logp, axis=1)
        idx = np.where(contrasted, np.argmax(star, axis=1), base_idx)
        self.base = xt[rows, base_idx].reshape(t, d)
        self.action = xt[rows, idx].reshape(t, d)
        # Cheap flags over every row (a NaN fails >=); the caller's exact check then looks at the picks.
        self.bandwidth_floored = not h_raw.min() >= min_bandwidth
        self.eps_floored = bool(logp_m.min() < floor)
        self._kept = (xt, mt, h, contrasted, base_idx, alpha)

    def unfloored_action(self) -> np.ndarray:
        """The pick with no epsilon floor on p_masked (log p_masked computed stably): what the default
        preset would choose if the floor did not exist."""
        xt, mt, h, contrasted, base_idx, alpha = self._kept
        logp_m = stable_cross_log_kde(xt, mt, h[:, 1])
        star = np.where(self.keep, contrast(self.logp, logp_m, alpha), -np.inf)
        idx = np.where(contrasted, np.argmax(star, axis=1), base_idx)
        return xt[np.arange(len(idx)), idx].reshape(self.action.shape)
