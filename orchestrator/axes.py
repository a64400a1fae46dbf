"""A sweep grid's axes: each a list of values, their product the grid, every value checked by one table
(AXIS_CHECKS) that names the axis and the value it rejects. Registries (maskers, scene shifts) are read when a
config is validated, so importing this module imports no worker."""

from __future__ import annotations

import math
from collections.abc import Callable

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from orchestrator.spec import DECODER_PRESETS, METHODS
from workers.registry import did_you_mean


def _in_range(what: str, low: float, high: float, high_open: bool = False) -> Callable:
    def check(x: float) -> float:
        if not (low <= x <= high) or (high_open and x == high):
            raise ValueError(f"{what} must lie in [{low:g}, {high:g}{')' if high_open else ']'}, got {x}")
        return float(x)
    return check


def _rule(ok: Callable, message: str) -> Callable:
    """A value check: ``ok(x)`` or a ValueError "<message>, got <x>"."""
    def check(x):
        if not ok(x):
            raise ValueError(f"{message}, got {x}")
        return x
    return check


def choice(value: str, choices: tuple[str, ...], what: str) -> str:
    if value not in choices:
        raise ValueError(f"unknown {what} '{value}'{did_you_mean(value, choices)} (choices: {', '.join(choices)})")
    return value


def _one_of(what: str, names: Callable[[], tuple[str, ...]]) -> Callable:
    """A name checked against a registry, looked up when a config is validated (registries import lazily)."""
    return lambda x: choice(x, tuple(names()), what)


def _maskers(registry: str) -> Callable[[], tuple[str, ...]]:
    def names() -> tuple[str, ...]:
        import workers.maskers as maskers

        found = getattr(maskers, registry)
        return tuple(found) if isinstance(found, tuple) else tuple(found.names())
    return names


def _shifts() -> tuple[str, ...]:
    """Every scene shift: the tabletop tasks' and SIMPLER's Bridge scenes' (which task takes which: config.py)."""
    from workers.simulators.bridge_scenes import BRIDGE_SHIFTS
    from workers.simulators.scenes import SHIFTS

    return (*SHIFTS.names(), *(s for s in BRIDGE_SHIFTS if s != "train"))


def _contrast_dims_name(x: str | list[int]) -> str | None:
    """A named set or an index list -> the set's name, or "i,j,..." for other lists; "arm" (the default)
    is None, so an explicit default and an unset axis give the same trial id."""
    from workers.pcd.config import CONTRAST_DIM_SETS, contrast_dims_of

    if isinstance(x, str) and x not in CONTRAST_DIM_SETS and not x.replace(",", "").strip().isdigit():
        raise ValueError(f"unknown contrast_dims '{x}'{did_you_mean(x, CONTRAST_DIM_SETS)} "
                         f"(choices: {', '.join(CONTRAST_DIM_SETS)}, "
                         "or a list of action-dim indices 0-6)")
    dims = contrast_dims_of(x)
    name = next((k for k, v in CONTRAST_DIM_SETS.items() if v == dims), None)
    return None if name == "arm" else name or ",".join(map(str, dims))


def _pcd_steps(x) -> tuple[int, int]:
    if not (len(x) == 2 and 0 <= x[0] < x[1]):
        raise ValueError(f"pcd_steps must be [start, stop) env steps with 0 <= start < stop, got {x}")
    return int(x[0]), int(x[1])


def _gripper_phase(x: str) -> str | None:
    from workers.pcd.config import GRIPPER_PHASES

    return None if choice(x, GRIPPER_PHASES, "gripper_phase") == "always" else x  # the default: one trial id


_finite = math.isfinite
# Each grid axis's value check, applied to every value of the axis (None, a decoder knob's "the preset's own
# value", is never checked); a check returns the value as stored, or raises a ValueError naming it.
AXIS_CHECKS: dict[str, Callable] = {
    "method": lambda x: choice(x, METHODS, "method"),
    "alpha": _rule(lambda a: a >= 0 and _finite(a), "alpha must be a finite number >= 0 (0 is the base policy)"),
    "annotator": _one_of("annotator", _maskers("ANNOTATORS")),
    "tracker": _one_of("tracker", _maskers("TRACKERS")),
    "inpainter": _one_of("inpainter", _maskers("INPAINTERS")),
    "beta": _rule(lambda b: 0 <= b < 1, "beta must lie in [0, 1)"),
    "strategy": _one_of("strategy", _maskers("STRATEGIES")),
    "decoder_preset": lambda x: choice(x, DECODER_PRESETS, "decoder_preset"),
    "shift": _one_of("shift", _shifts),
    "cfg_weight": _rule(lambda w: w > 0, "cfg_weight must be > 0 (1 = no guidance)"),
    "cfg_start": _rule(lambda k: k >= 0, "cfg_start must be >= 0"),
    "num_samples": _rule(lambda n: n >= 2, "num_samples must be >= 2 (KDE-PM needs a spread)"),
    "plausibility": _in_range("plausibility", 0.0, 1.0, high_open=True),
    "keep_threshold": _in_range("keep_threshold", 0.0, 1.0),
    "bandwidth_factor": _rule(lambda x: x > 0 and _finite(x), "bandwidth_factor must be a finite number > 0"),
    "contrast_dims": _contrast_dims_name,
    "pcd_steps": _pcd_steps,
    "gripper_phase": _gripper_phase,
}


MEMBERS = ("tasks", "policies")  # Grid fields that are not axes: which of the config's tasks and policies it holds


def _list(default) -> Field:
    return Field(default_factory=lambda: [default], min_length=1)


class Grid(BaseModel):
    """One grid of a sweep: every axis is a list of values (their product is the grid); AXIS_CHECKS checks
    each value. Decoder knobs (plausibility ... gripper_phase) are for PCD trials only, None = the preset's
    own value (docs/configs.md)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    method: list[str] = Field(default_factory=lambda: ["base", "pcd"], min_length=1)
    alpha: list[float] = _list(1.0)
    annotator: list[str] = _list("gt")
    tracker: list[str] = _list("gt")
    inpainter: list[str] = _list("telea")
    beta: list[float] = _list(0.0)
    strategy: list[str] = _list("all")
    decoder_preset: list[str] = _list("default")
    shift: list[str] = _list("train")
    cfg_weight: list[float] = _list(1.5)
    cfg_start: list[int] = _list(0)
    num_samples: list[int] = _list(24)
    plausibility: list[float | None] = _list(None)  # token policies
    keep_threshold: list[float | None] = _list(None)  # sample policies
    bandwidth_factor: list[float | None] = _list(None)  # sample policies
    contrast_dims: list[str | list[int] | None] = _list(None)
    pcd_steps: list[tuple[int, int] | None] = _list(None)
    gripper_phase: list[str | None] = _list(None)
    # MEMBERS: a sub-grid may hold only some of the config's tasks and policies (None: all of them), so a study
    # can run a different scene list per (task, policy) pair (configs/preregistered/bridge_shift.yaml).
    tasks: list[str] | None = Field(default=None, min_length=1)
    policies: list[str] | None = Field(default=None, min_length=1)

    @field_validator(*AXIS_CHECKS)
    @classmethod
    def _check_values(cls, v, info: ValidationInfo):
        check = AXIS_CHECKS[info.field_name]
        return [None if x is None else check(x) for x in v]
