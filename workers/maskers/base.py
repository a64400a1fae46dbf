"""The masker contract: reset once per episode, then mask(obs) every step."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from workers.registry import Registry
from workers.simulators.base import Observation


@dataclass
class MaskResult:
    """``masked``: the observation with task objects inpainted away (same cameras).
    ``masks``: camera -> bool [H, W] of what was removed. ``ok``: False when nothing could be
    masked (PCD then returns the base action for this step). ``timings``: stage -> milliseconds."""

    masked: Observation
    masks: dict[str, np.ndarray]
    ok: bool
    timings: dict[str, float] = field(default_factory=dict)


class Masker(Protocol):
    def reset(self, first_obs: Observation, instruction: str, objects: tuple[str, ...]) -> None: ...

    def mask(self, obs: Observation) -> MaskResult: ...


MASKERS: Registry = Registry("masker")
"""name -> factory(**options) -> Masker. Filled by the masker modules (see workers/maskers/__init__.py)."""
