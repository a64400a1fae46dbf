"""KDE-PM: PCD for policies that only give samples (diffusion, flow matching).

For every action element (t, d), a 1-D Gaussian KDE over N samples, evaluated on the N original
samples themselves. p* = p · (p / p_masked)^α; entries with p < keep_threshold · max p are dropped;
each element takes the sample value with the largest p* (elements of different samples can mix).
Contrasted dims follow cfg.contrast_dims; the others take the argmax of p.
"""

from __future__ import annotations

import numpy as np

from workers.pcd.config import KDEConfig

_LOG_SQRT_2PI = 0.5 * np.log(2 * np.pi)


def bandwidth(x: np.ndarray, factor: float) -> np.ndarray:
    """Silverman's rule per element: factor · 1.06 · std(ddof=1) · N^(-1/5); x is [N, ...]."""
    n = x.shape[0]
    return factor * 1.06 * np.std(x, axis=0, ddof=1) * n ** (-0.2)


def kde_on_grid(grid: np.ndarray, samples: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Density of the KDE of ``samples`` [N, ...] with bandwidth h [...] at ``grid`` [M, ...]."""
    z = (grid[:, None] - samples[None, :]) / h
    return np.exp(-0.5 * z**2).sum(axis=1) / (samples.shape[0] * h * np.sqrt(2 * np.pi))


def log_kde_on_grid(grid: np.ndarray, samples: np.ndarray, h: np.ndarray) -> np.ndarray:
    z = (grid[:, None] - samples[None, :]) / h
    e = -0.5 * z**2
    top = e.max(axis=1)
    return top + np.log(np.exp(e - top[:, None]).sum(axis=1)) - np.log(samples.shape[0] * h) - _LOG_SQRT_2PI


def _pick(x: np.ndarray, score: np.ndarray) -> np.ndarray:
    """Per element, the value of the sample with the largest score (first on ties)."""
    idx = np.argmax(score, axis=0)
    return np.take_along_axis(x, idx[None], axis=0)[0]


def base_action(x: np.ndarray, cfg: KDEConfig) -> np.ndarray:
    """The KDE mode pick of the original samples alone (what α = 0 returns)."""
    x = np.asarray(x, dtype=np.float64)
    h = bandwidth(x, cfg.bandwidth_factor)
    if cfg.safe:
        if not np.all(np.isfinite(x)):
            raise ValueError("policy samples are not finite")
        h = np.maximum(np.nan_to_num(h, nan=0.0), cfg.min_bandwidth)
        return _pick(x, log_kde_on_grid(x, x, h))
    return _pick(x, kde_on_grid(x, x, h))


def decode_samples(x: np.ndarray, x_masked: np.ndarray | None, cfg: KDEConfig) -> np.ndarray:
    """x, x_masked: [N, T, D] samples for the original and the masked observation -> action [T, D]."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 3 or x.shape[0] < 2:
        raise ValueError(f"samples must be [N >= 2, T, D], got shape {x.shape}")
    if cfg.alpha == 0 or x_masked is None:
        return base_action(x, cfg)
    x_masked = np.asarray(x_masked, dtype=np.float64)
    if cfg.safe and not np.all(np.isfinite(x)):
        raise ValueError("policy samples are not finite")
    if cfg.safe and not np.all(np.isfinite(x_masked)):
        return base_action(x, cfg)  # a broken masked forward never steers the action
    if x_masked.shape[1:] != x.shape[1:] or x_masked.shape[0] < 2:
        raise ValueError(f"masked samples {x_masked.shape} do not match original samples {x.shape}")
    star = _safe_scores(x, x_masked, cfg) if cfg.safe else _reference_scores(x, x_masked, cfg)
    out = star[0]
    base_dims = [d for d in range(x.shape[2]) if d not in cfg.contrast_dims]
    out[:, base_dims] = star[1][:, base_dims]
    return out


def _reference_scores(x, x_masked, cfg):
    p = kde_on_grid(x, x, bandwidth(x, cfg.bandwidth_factor))
    p_m = kde_on_grid(x, x_masked, bandwidth(x_masked, cfg.bandwidth_factor))
    with np.errstate(divide="ignore", invalid="ignore"):
        star = p * (p / p_m) ** cfg.alpha
    keep = p >= cfg.keep_threshold * p.max(axis=0, keepdims=True)
    star = np.where(keep, star, 0.0)
    return _pick(x, star), _pick(x, p)


def _safe_scores(x, x_masked, cfg):
    h = np.maximum(np.nan_to_num(bandwidth(x, cfg.bandwidth_factor), nan=0.0), cfg.min_bandwidth)
    h_m = np.maximum(np.nan_to_num(bandwidth(x_masked, cfg.bandwidth_factor), nan=0.0), cfg.min_bandwidth)
    logp = log_kde_on_grid(x, x, h)
    logp_m = np.maximum(log_kde_on_grid(x, x_masked, h_m), np.log(cfg.eps))
    star = (1 + cfg.alpha) * logp - cfg.alpha * logp_m
    keep = logp >= np.log(cfg.keep_threshold) + logp.max(axis=0, keepdims=True) if cfg.keep_threshold > 0 \
        else np.ones_like(logp, dtype=bool)
    star = np.where(keep, star, -np.inf)
    return _pick(x, star), _pick(x, logp)
