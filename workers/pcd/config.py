"""Decoder settings as frozen values, with the reference implementation's presets.

``reference`` presets reproduce the authors' code (see README, "PCD semantics"), quirks included;
the default presets add what the reference lacks: log-space arithmetic, an epsilon floor,
a bandwidth floor for zero-variance samples, and a guarantee that NaN never escapes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

# OpenVLA's action layout: [dx, dy, dz, rx, ry, rz, gripper]; the reference contrasts dims 0-5.
ARM_DIMS: tuple[int, ...] = (0, 1, 2, 3, 4, 5)


def _check_common(alpha: float, contrast_dims: tuple[int, ...]) -> None:
    if not alpha >= 0:
        raise ValueError(f"alpha must be >= 0 (alpha = 0 is the base policy), got {alpha!r}")
    if any(d < 0 for d in contrast_dims):
        raise ValueError(f"contrast_dims must be non-negative indices, got {contrast_dims!r}")


@dataclass(frozen=True)
class TokenContrastConfig:
    """Contrast for autoregressive action-token policies.

    ``masked_prefix``: "own" conditions the masked decode on its own greedy tokens (the reference);
    "chosen" conditions both decodes on the tokens PCD actually chose (the consistent variant).
    ``plausibility``: VCD's adaptive cutoff, keep tokens with p >= plausibility * max p (0 = off).
    ``safe``: contrast log-softmax values, fall back to the base token where the masked
    distribution is not finite. With ``safe=False`` raw logits are contrasted as the reference does.
    """

    alpha: float = 0.8
    contrast_dims: tuple[int, ...] = ARM_DIMS
    masked_prefix: Literal["own", "chosen"] = "chosen"
    plausibility: float = 0.0
    safe: bool = True

    def __post_init__(self) -> None:
        _check_common(self.alpha, self.contrast_dims)
        if self.masked_prefix not in ("own", "chosen"):
            raise ValueError(f"masked_prefix must be 'own' or 'chosen', got {self.masked_prefix!r}")
        if not 0.0 <= self.plausibility < 1.0:
            raise ValueError(f"plausibility must lie in [0, 1), got {self.plausibility!r}")

    @classmethod
    def reference(cls, alpha: float = 0.8) -> TokenContrastConfig:
        """The authors' OpenVLA decoding: raw logits, masked decode on its own tokens, no cutoff."""
        return cls(alpha=alpha, masked_prefix="own", plausibility=0.0, safe=False)

    def with_alpha(self, alpha: float) -> TokenContrastConfig:
        return replace(self, alpha=alpha)


@dataclass(frozen=True)
class KDEConfig:
    """KDE-PM for diffusion / flow policies (per-element Gaussian KDE over N samples).

    Bandwidth h = bandwidth_factor * 1.06 * std * N^(-1/5), std with ddof=1, per KDE.
    ``keep_threshold``: zero p* wherever p < keep_threshold * max p (plausibility).
    ``safe``: log-space densities, h floored at ``min_bandwidth``, log p_masked floored at
    log(eps). With ``safe=False`` the reference arithmetic runs as-is (inf/NaN possible).
    """

    alpha: float = 1.0
    bandwidth_factor: float = 2.0
    keep_threshold: float = 0.5
    contrast_dims: tuple[int, ...] = ARM_DIMS
    safe: bool = True
    eps: float = 1e-12
    min_bandwidth: float = 1e-6

    def __post_init__(self) -> None:
        _check_common(self.alpha, self.contrast_dims)
        if not self.bandwidth_factor > 0:
            raise ValueError(f"bandwidth_factor must be > 0, got {self.bandwidth_factor!r}")
        if not 0.0 <= self.keep_threshold <= 1.0:
            raise ValueError(f"keep_threshold must lie in [0, 1], got {self.keep_threshold!r}")
        if not (self.eps > 0 and self.min_bandwidth > 0):
            raise ValueError("eps and min_bandwidth must be > 0")

    @classmethod
    def reference_octo(cls, alpha: float = 1.0) -> KDEConfig:
        """Octo defaults from the authors' code: N=24 samples, bandwidth factor 2.0, keep 0.5."""
        return cls(alpha=alpha, bandwidth_factor=2.0, keep_threshold=0.5, safe=False)

    @classmethod
    def reference_pi0(cls, alpha: float = 0.2) -> KDEConfig:
        """π0 defaults from the authors' code: N=24 samples, bandwidth factor 1.0, keep 0.5."""
        return cls(alpha=alpha, bandwidth_factor=1.0, keep_threshold=0.5, safe=False)

    def with_alpha(self, alpha: float) -> KDEConfig:
        return replace(self, alpha=alpha)
