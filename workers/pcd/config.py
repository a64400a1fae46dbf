"""Decoder settings as frozen values, with the reference implementation's presets.

``reference`` presets reproduce the authors' code (see docs and README, "PCD semantics"), quirks included:
- tokens (OpenVLA): two independent greedy decodes, original and masked, each conditioned on its own
  earlier argmax tokens; raw scores combined as (1+α)·s − α·s_masked on dims 0-5; the gripper is the
  original decode's own; per-dim argmax; no plausibility cutoff;
- KDE-PM for Octo (the JAX path): std with ddof = 0, bandwidth factor 2.0, keep 0.5, α = 1;
- KDE-PM for π0 (the torch path): std with ddof = 1, bandwidth factor 1.0, keep 0.5, α = 0.2 (the
  authors' π0 samples are bfloat16: ``sample_dtype="bfloat16"`` rounds ours the same way).

The ``exact`` preset is the paper's formula as written, p* ∝ p^(1+α) / p_masked^α, in log space with no
epsilon floor: for sample policies the default preset's KDE without its floor on p_masked (log p_masked
computed stably, so it never underflows; the bandwidth floor for zero-variance samples stays, and is counted),
for token policies the reference decode (two independent greedy decodes: log-softmax and raw scores pick
the same token, and it has no floor).

The default presets add what the reference lacks: log-space arithmetic, an epsilon floor, a bandwidth
floor for zero-variance samples, a fallback to the base action when the masked pass is not finite, and
near-ties that go to the base's pick. Each of those safeguards is counted whenever it changes a decision
(``pcd_fallback`` in every trial result), so a default-preset result says how often it was not PCD.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

# OpenVLA's action layout: [dx, dy, dz, rx, ry, rz, gripper]; the reference contrasts dims 0-5.
ARM_DIMS: tuple[int, ...] = (0, 1, 2, 3, 4, 5)
CONTRAST_DIM_SETS: dict[str, tuple[int, ...]] = {"arm": ARM_DIMS, "translation": (0, 1, 2), "xy": (0, 1)}
NUM_ACTION_DIMS = 7
TOKEN_PREFIXES = ("independent", "chosen", "mixed")
SAMPLE_DTYPES = ("bfloat16",)


def contrast_dims_of(value: str | tuple[int, ...] | list[int] | None) -> tuple[int, ...]:
    """A named set (``arm``, ``translation``, ``xy``), a comma list ("0,2") or indices -> sorted indices."""
    if value is None:
        return ARM_DIMS
    if isinstance(value, str):
        if value in CONTRAST_DIM_SETS:
            return CONTRAST_DIM_SETS[value]
        try:
            value = [int(v) for v in value.split(",")]
        except ValueError:
            raise ValueError(f"contrast_dims must be one of {', '.join(CONTRAST_DIM_SETS)} or a list of "
                             f"indices, got {value!r}") from None
    dims = tuple(sorted({int(v) for v in value}))
    if not dims or any(not 0 <= d < NUM_ACTION_DIMS for d in dims):
        raise ValueError(f"contrast_dims must be indices in 0..{NUM_ACTION_DIMS - 1}, got {list(value)!r}")
    return dims


def check_alpha(alpha: float) -> float:
    """The one check of alpha, for a decoder config and for a sweep grid's values alike."""
    if not (alpha >= 0 and math.isfinite(alpha)):
        raise ValueError(f"alpha must be a finite number >= 0 (0 is the base policy), got {alpha!r}")
    return alpha


def _check_common(alpha: float, contrast_dims: tuple[int, ...]) -> None:
    check_alpha(alpha)
    if any(d < 0 for d in contrast_dims):
        raise ValueError(f"contrast_dims must be non-negative indices, got {contrast_dims!r}")


class _Contrast:
    """What both decoder configs share: alpha, and whether it contrasts at all."""

    alpha: float

    @property
    def contrasts(self) -> bool:
        """alpha > 0; at alpha 0 the decoder is the base policy, and the masked pass is never needed."""
        return self.alpha > 0


@dataclass(frozen=True)
class TokenContrastConfig(_Contrast):
    """Contrast for autoregressive action-token policies.

    ``prefix``, what each decode is conditioned on at dim d:
    - "independent": the original decode on its own greedy tokens, the masked decode on its own (the
      reference: neither ever sees the contrasted tokens);
    - "chosen": both on the tokens PCD chose (the consistent variant, and the default: every dim is
      decoded given the action actually taken so far);
    - "mixed": the original on the chosen tokens, the masked on its own (what this project's
      ``reference`` preset did before it was corrected; kept to re-read old stores).
    ``plausibility``: VCD's adaptive cutoff, keep tokens with p >= plausibility * max p (0 = off).
    ``safe``: contrast log-softmax values, fall back to the base token where the masked
    distribution is not finite, send near-ties to the base's favourite. With ``safe=False`` raw
    scores are contrasted as the reference does.
    """

    alpha: float = 0.8
    contrast_dims: tuple[int, ...] = ARM_DIMS
    prefix: Literal["independent", "chosen", "mixed"] = "chosen"
    plausibility: float = 0.0
    safe: bool = True

    def __post_init__(self) -> None:
        _check_common(self.alpha, self.contrast_dims)
        if self.prefix not in TOKEN_PREFIXES:
            raise ValueError(f"prefix must be one of {', '.join(TOKEN_PREFIXES)}, got {self.prefix!r}")
        if not 0.0 <= self.plausibility < 1.0:
            raise ValueError(f"plausibility must lie in [0, 1), got {self.plausibility!r}")
    @classmethod
    def reference(cls, alpha: float = 0.8) -> TokenContrastConfig:
        """The authors' OpenVLA decoding: two independent greedy decodes, raw scores, no cutoff."""
        return cls(alpha=alpha, prefix="independent", plausibility=0.0, safe=False)


@dataclass(frozen=True)
class KDEConfig(_Contrast):
    """KDE-PM for diffusion / flow policies (per-element Gaussian KDE over N samples).

    Bandwidth h = bandwidth_factor * 1.06 * std * N^(-1/5), std with ``std_ddof``, per KDE.
    ``keep_threshold``: zero p* wherever p < keep_threshold * max p (plausibility).
    ``sample_dtype="bfloat16"`` rounds the samples to bfloat16 before the KDE (π0 parity runs).
    ``safe``: log-space densities, h floored at ``min_bandwidth``, log p_masked floored at
    log(eps) unless ``floor_masked`` is False (the ``exact`` preset). With ``safe=False`` the reference
    arithmetic runs as-is (inf/NaN possible).
    """

    alpha: float = 1.0
    bandwidth_factor: float = 2.0
    keep_threshold: float = 0.5
    contrast_dims: tuple[int, ...] = ARM_DIMS
    std_ddof: int = 1
    sample_dtype: str | None = None
    safe: bool = True
    eps: float = 1e-12
    min_bandwidth: float = 1e-6
    floor_masked: bool = True  # the epsilon floor on p_masked (safe only); False: the ``exact`` preset

    def __post_init__(self) -> None:
        _check_common(self.alpha, self.contrast_dims)
        if not (self.bandwidth_factor > 0 and self.bandwidth_factor != float("inf")):
            raise ValueError(f"bandwidth_factor must be a finite number > 0, got {self.bandwidth_factor!r}")
        if not 0.0 <= self.keep_threshold <= 1.0:
            raise ValueError(f"keep_threshold must lie in [0, 1], got {self.keep_threshold!r}")
        if self.std_ddof not in (0, 1):
            raise ValueError(f"std_ddof must be 0 (JAX's jnp.std) or 1 (torch.std), got {self.std_ddof!r}")
        if self.sample_dtype is not None and self.sample_dtype not in SAMPLE_DTYPES:
            raise ValueError(f"sample_dtype must be None or one of {SAMPLE_DTYPES}, got {self.sample_dtype!r}")
        if not (self.eps > 0 and self.min_bandwidth > 0):
            raise ValueError("eps and min_bandwidth must be > 0")

    @classmethod
    def exact(cls, alpha: float = 1.0) -> KDEConfig:
        """The paper's formula in log space, with no epsilon floor on p_masked (the default preset otherwise)."""
        return cls(alpha=alpha, floor_masked=False)

    @classmethod
    def reference_octo(cls, alpha: float = 1.0) -> KDEConfig:
        """Octo, from the authors' JAX code: N=24 samples, jnp.std (ddof 0), bandwidth factor 2.0, keep 0.5."""
        return cls(alpha=alpha, bandwidth_factor=2.0, keep_threshold=0.5, std_ddof=0, safe=False)

    @classmethod
    def reference_pi0(cls, alpha: float = 0.2, sample_dtype: str | None = None) -> KDEConfig:
        """π0, from the authors' torch code: N=24 samples, torch.std (ddof 1), bandwidth factor 1.0, keep 0.5.
        ``sample_dtype="bfloat16"`` for parity with their bfloat16 model (off: our policies are float32)."""
        return cls(alpha=alpha, bandwidth_factor=1.0, keep_threshold=0.5, std_ddof=1, sample_dtype=sample_dtype,
                   safe=False)


GRIPPER_PHASES = ("always", "open", "closed")


@dataclass(frozen=True)
class PCDWindow:
    """When PCD acts within an episode: env steps in [start, stop) (``steps``; None = every step) and a
    gripper phase (``open``: only while the gripper is open, ``closed``: only while it is closed).
    Outside the window the step gets the base action (the masker still tracks, so masks stay current)."""

    steps: tuple[int, int] | None = None
    gripper_phase: str = "always"

    def __post_init__(self) -> None:
        if self.steps is not None:
            start, stop = self.steps
            if not 0 <= start < stop:
                raise ValueError(f"pcd_steps must be [start, stop) with 0 <= start < stop, got {list(self.steps)}")
        if self.gripper_phase not in GRIPPER_PHASES:
            raise ValueError(f"gripper_phase must be one of {', '.join(GRIPPER_PHASES)}, got {self.gripper_phase!r}")

    def active(self, step: int, gripper_closed: bool) -> bool:
        if self.steps is not None and not self.steps[0] <= step < self.steps[1]:
            return False
        return self.gripper_phase == "always" or (self.gripper_phase == "closed") == gripper_closed
