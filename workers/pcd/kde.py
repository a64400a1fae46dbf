"""KDE-PM: PCD for policies that only give samples (diffusion, flow matching).

For every action element (t, d), a 1-D Gaussian KDE over N samples, evaluated on the N original
samples themselves. p* = p · (p / p_masked)^α; entries with p < keep_threshold · max p are dropped;
each element takes the sample value with the largest p* (elements of different samples can mix).
Contrasted dims follow cfg.contrast_dims; the others take the argmax of p.

``decide`` computes the base pick and the contrasted pick from one KDE of the original samples, and
says whether a default-preset safeguard (bandwidth floor, epsilon floor on p_masked, non-finite masked
samples) changed the contrasted pick. Callers that execute only the first steps of a chunk pass only
those steps: every element is decoded on its own, so the picks are the same.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workers.pcd.config import KDEConfig
from workers.pcd.contrast import contrast
from workers.pcd.kde_default import Decision, row_bandwidths, self_log_kde

_LOG_SQRT_2PI = 0.5 * np.log(2 * np.pi)
# What changed a contrasted pick, as ``KDEDecision.reason`` (and a trial's ``pcd_fallback_by``) names it:
# - bandwidth_floor: a zero-variance sample set's bandwidth floored at min_bandwidth (the pick is compared with
#   the one with neither floor, so where both floors acted it is counted here);
# - eps_floor: the epsilon floor on p_masked (the default preset; never the exact one);
# - masked_nonfinite: the masked pass gave non-finite samples, so the base pick was used.
FALLBACK_REASONS = ("bandwidth_floor", "eps_floor", "masked_nonfinite")


def round_bfloat16(x: np.ndarray) -> np.ndarray:
    """Round to the nearest bfloat16 (ties to even), as torch's ``.to(torch.bfloat16)`` does; float64 out."""
    f = np.ascontiguousarray(x, dtype=np.float32)
    bits = f.view(np.uint32).astype(np.uint64)
    rounded = ((bits + 0x7FFF + ((bits >> 16) & 1)) & 0xFFFF0000).astype(np.uint32).view(np.float32)
    return np.where(np.isnan(f), f, rounded).astype(np.float64)


def bandwidth(x: np.ndarray, factor: float, ddof: int = 1) -> np.ndarray:
    """Silverman's rule per element: factor · 1.06 · std(ddof) · N^(-1/5); x is [N, ...]."""
    n = x.shape[0]
    return factor * 1.06 * np.std(x, axis=0, ddof=ddof) * n ** (-0.2)


def kde_on_grid(grid: np.ndarray, samples: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Density of the KDE of ``samples`` [N, ...] with bandwidth h [...] at ``grid`` [M, ...]."""
    z = (grid[:, None] - samples[None, :]) / h
    return np.exp(-0.5 * z**2).sum(axis=1) / (samples.shape[0] * h * np.sqrt(2 * np.pi))


def log_kde_on_grid(grid: np.ndarray, samples: np.ndarray, h: np.ndarray) -> np.ndarray:
    """log of ``kde_on_grid``, computed stably (the largest kernel term factored out)."""
    z = (grid[:, None] - samples[None, :]) / h
    e = -0.5 * z * z
    top = e.max(axis=1)
    return top + np.log(np.exp(e - top[:, None]).sum(axis=1)) - np.log(samples.shape[0] * h) - _LOG_SQRT_2PI


def _pick(x: np.ndarray, score: np.ndarray) -> np.ndarray:
    """Per element, the value of the sample with the largest score (first on ties)."""
    idx = np.argmax(score, axis=0)
    return np.take_along_axis(x, idx[None], axis=0)[0]


@dataclass(frozen=True)
class KDEDecision:
    action: np.ndarray  # [T, D]: contrasted dims from p*, the others from p
    base: np.ndarray  # [T, D]: the KDE mode pick of the original samples alone (what alpha = 0 returns)
    fallback: bool  # a safeguard changed the contrasted pick (default and exact presets only)
    reason: str | None = None  # which one: one of FALLBACK_REASONS, None where none did


def _prepare(x, cfg: KDEConfig) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    return round_bfloat16(x) if cfg.sample_dtype == "bfloat16" else x


def _keep(logp: np.ndarray, cfg: KDEConfig) -> np.ndarray:
    if cfg.keep_threshold <= 0:
        return np.ones_like(logp, dtype=bool)
    return logp >= np.log(cfg.keep_threshold) + logp.max(axis=0, keepdims=True)


def base_action(x: np.ndarray, cfg: KDEConfig) -> np.ndarray:
    """The KDE mode pick of the original samples alone (what α = 0 returns); one sample is its own pick (the policy
    as it runs without PCD)."""
    x = _prepare(x, cfg)
    if len(x) == 1:
        return x[0]
    if cfg.safe:
        if not np.all(np.isfinite(x)):
            raise ValueError("policy samples are not finite")
        xt = np.ascontiguousarray(x.reshape(x.shape[0], -1).T)
        h = np.fmax(row_bandwidths(xt, cfg.bandwidth_factor, cfg.std_ddof), cfg.min_bandwidth)
        return xt[np.arange(len(xt)), np.argmax(self_log_kde(xt, h), axis=1)].reshape(x.shape[1:])
    with np.errstate(all="ignore"):
        return _pick(x, kde_on_grid(x, x, bandwidth(x, cfg.bandwidth_factor, cfg.std_ddof)))


def decide(x: np.ndarray, x_masked: np.ndarray | None, cfg: KDEConfig) -> KDEDecision:
    """x, x_masked: [N, T, D] samples for the original and the masked observation."""
    x = _prepare(x, cfg)
    if x.ndim != 3 or x.shape[0] < 2:
        raise ValueError(f"samples must be [N >= 2, T, D], got shape {x.shape}")
    if not cfg.contrasts or x_masked is None:
        base = base_action(x, cfg)
        return KDEDecision(base, base, False)
    x_masked = _prepare(x_masked, cfg)
    if x_masked.shape[1:] != x.shape[1:] or x_masked.shape[0] < 2:
        raise ValueError(f"masked samples {x_masked.shape} do not match original samples {x.shape}")
    if not cfg.safe:
        return _reference(x, x_masked, cfg)
    if not np.isfinite(x.sum() + x_masked.sum()):  # a finite sum means every sample is finite
        if not np.isfinite(x).all():
            raise ValueError("policy samples are not finite")
        if not np.isfinite(x_masked).all():
            base = base_action(x, cfg)  # a broken masked forward never steers the action
            return KDEDecision(base, base, True, "masked_nonfinite")
    return _safe(x, x_masked, cfg)


def decode_samples(x: np.ndarray, x_masked: np.ndarray | None, cfg: KDEConfig) -> np.ndarray:
    """x, x_masked: [N, T, D] samples for the original and the masked observation -> action [T, D]."""
    return decide(x, x_masked, cfg).action


def _combine(cfg: KDEConfig, contrasted: np.ndarray, base: np.ndarray) -> np.ndarray:
    out = base.copy()
    dims = [d for d in cfg.contrast_dims if d < base.shape[1]]
    out[:, dims] = contrasted[:, dims]
    return out


def _reference(x, x_masked, cfg):
    with np.errstate(all="ignore"):
        p = kde_on_grid(x, x, bandwidth(x, cfg.bandwidth_factor, cfg.std_ddof))
        p_m = kde_on_grid(x, x_masked, bandwidth(x_masked, cfg.bandwidth_factor, cfg.std_ddof))
        star = p * (p / p_m) ** cfg.alpha
        keep = p >= cfg.keep_threshold * p.max(axis=0, keepdims=True)
    base = _pick(x, p)
    return KDEDecision(_combine(cfg, _pick(x, np.where(keep, star, 0.0)), base), base, False)


def _safe(x, x_masked, cfg):
    fast = Decision(x, x_masked, cfg.alpha, cfg.bandwidth_factor, cfg.keep_threshold, cfg.std_ddof,
                    tuple(cfg.contrast_dims), cfg.eps if cfg.floor_masked else None, cfg.min_bandwidth)
    reason = None
    if fast.bandwidth_floored:  # compare with the pick that has neither floor (NaN/inf where h = 0)
        unguarded = _unguarded(x, x_masked, bandwidth(x, cfg.bandwidth_factor, cfg.std_ddof),
                               bandwidth(x_masked, cfg.bandwidth_factor, cfg.std_ddof), cfg)
        if not np.array_equal(_combine(cfg, unguarded, fast.base), fast.action):
            reason = "bandwidth_floor"
    elif fast.eps_floored and not np.array_equal(fast.unfloored_action(), fast.action):
        reason = "eps_floor"  # the epsilon floor acted somewhere, and the pick differs without it
    return KDEDecision(fast.action, fast.base, reason is not None, reason)


def _unguarded(x, x_masked, h, h_m, cfg):
    """The same log-space pick with neither floor (a zero bandwidth gives NaN/inf, as the reference would)."""
    with np.errstate(all="ignore"):
        logp = log_kde_on_grid(x, x, h)
        logp_m = log_kde_on_grid(x, x_masked, h_m)
        star = np.where(_keep(logp, cfg), contrast(logp, logp_m, cfg.alpha), -np.inf)
    return _pick(x, star)
