"""A trial's axes, one declaration each: everything else about an axis derives from its entry in AXES.

An ``Axis`` says what the axis is (name, value type, the grid's default), how a value is checked, which
methods and family contracts it applies to (a trial of any other sits at the axis's ``off`` value, so cells
never multiply by an axis their method ignores), whether a table's cell groups by it, and how a cell's
setting labels it. From the table come the sweep config's ``Grid`` model, the ``TrialSpec`` fields and their
JSON (orchestrator.spec), the grid expansion and its size cap (orchestrator.grid, config.trial_bound),
``axis_sizes``, the cell key, the report's cell columns, the W&B columns and the setting labels. Adding an
axis is one entry here plus what it does (tests/test_axes.py registers one and follows it through).

Registries (maskers, scene shifts, methods) are read when a config is validated, so importing this module
imports no worker.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import entry_points

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, create_model, field_validator

from orchestrator.methods import METHODS, Method
from workers.pcd.build import PRESETS
from workers.pcd.config import CONTRAST_DIM_SETS, GRIPPER_PHASES, check_alpha, contrast_dims_of
from workers.registry import did_you_mean
from workers.simulators.scenes import SHIFTS


def choice(value: str, choices, what: str) -> str:
    choices = tuple(choices)
    if value not in choices:
        raise ValueError(f"unknown {what} '{value}'{did_you_mean(value, choices)} (choices: {', '.join(choices)})")
    return value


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


def _one_of(what: str, names: Callable[[], tuple[str, ...]]) -> Callable:
    """A name checked against a registry, looked up when a config is validated (registries import lazily)."""
    return lambda x: choice(x, names(), what)


def _maskers(registry: str) -> Callable[[], tuple[str, ...]]:
    def names() -> tuple[str, ...]:
        import workers.maskers as maskers  # lazy: the masker units import cv2 and torch

        found = getattr(maskers, registry)
        return tuple(found) if isinstance(found, tuple) else tuple(found.names())
    return names


def _shifts() -> tuple[str, ...]:
    """Every scene shift: the tabletop tasks' and SIMPLER's Bridge scenes' (which task takes which: config.py)."""
    from workers.simulators.bridge_scenes import BRIDGE_SHIFTS  # lazy: the simulator registries import sapien

    return (*SHIFTS.names(), *(s for s in BRIDGE_SHIFTS if s != "train"))


def _contrast_dims_name(x: str | list[int]) -> str | None:
    """A named set or an index list -> the set's name, or "i,j,..." for other lists; "arm" (the default)
    is None, so an explicit default and an unset axis give the same trial id."""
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


def _chunk_execution(k: int) -> int | None:
    """Actions executed open loop per decision; 1 (a decision every step, the default) is None: one trial id."""
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ValueError(f"chunk_execution must be a whole number of steps >= 1, got {k!r}")
    return None if k == 1 else k


def _gripper_phase(x: str) -> str | None:
    return None if choice(x, GRIPPER_PHASES, "gripper_phase") == "always" else x  # the default: one trial id


def _method(x: str) -> str:
    return choice(x, METHODS.names(), "method")


def _shown(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _every(_: Method) -> bool:
    return True


def _contrasts(m: Method) -> bool:
    return m.contrasts


def _masks(m: Method) -> bool:
    return m.masks


def _guides(m: Method) -> bool:
    return m.guides


@dataclass(frozen=True)
class Axis:
    """One axis of a trial. ``default``: the grid's values when a config leaves the axis out; ``check``: a
    value -> the value as stored, or a ValueError naming it (None, "the preset's own value", is never
    checked); ``applies``: the methods it is varied for; ``contract``: "token" or "sample" where it means
    something for one family contract only; ``off``: its value wherever it does not apply; ``cell``: tables
    group by it; ``optional``: it enters a trial's JSON (so its id) only when set, so trials stored before
    the axis existed keep their ids; ``short`` / ``show``: its label among a cell's decoder knobs
    ("keep=0.5"); ``grid``: False for a field the trial derives (preset_version); ``scene``: part of the
    scene a base trial is paired on; ``parse``: a stored JSON value -> the spec's value."""

    name: str
    type: object
    default: tuple = (None,)
    check: Callable | None = None
    applies: Callable[[Method], bool] = _every
    contract: str | None = None
    off: object = None
    cell: bool = True
    optional: bool = False
    short: str | None = None
    show: Callable = _shown
    grid: bool = True
    scene: bool = False
    parse: Callable | None = None

    def used_by(self, method: Method, contract: str) -> bool:
        return self.applies(method) and self.contract in (None, contract)


_finite = math.isfinite
AXES: list[Axis] = [
    Axis("shift", str, ("train",), _one_of("shift", _shifts), scene=True),
    # the config's episode cap (SweepConfig.max_steps, e.g. a smoke scale's): part of the scene, so a capped
    # trial pairs and pools with capped trials only; unset (the task's own horizon) keeps every stored id
    Axis("max_steps", int | None, optional=True, grid=False, scene=True),
    # how many actions of each decided chunk run open loop before the next decision (sample policies; every
    # method, so a PCD trial pairs with a base trial that executes its chunks alike); unset = 1, every step
    Axis("chunk_execution", int | None, check=_chunk_execution, contract="sample", optional=True, scene=True),
    Axis("method", str, ("base", "pcd"), _method),
    # only PCD contrasts: every other method decodes at alpha 0, the base policy (the one place it is decided)
    Axis("alpha", float, (1.0,), check_alpha, applies=_contrasts, off=0.0),
    Axis("annotator", str, ("gt",), _one_of("annotator", _maskers("ANNOTATORS")), applies=_masks),
    Axis("tracker", str, ("gt",), _one_of("tracker", _maskers("TRACKERS")), applies=_masks),
    Axis("inpainter", str, ("telea",), _one_of("inpainter", _maskers("INPAINTERS")), applies=_masks),
    Axis("beta", float, (0.0,), _rule(lambda b: 0 <= b < 1, "beta must lie in [0, 1)"), applies=_masks, off=0.0),
    Axis("strategy", str, ("all",), _one_of("strategy", _maskers("STRATEGIES")), applies=_masks),
    Axis("cfg_weight", float, (1.5,), _rule(lambda w: w > 0, "cfg_weight must be > 0 (1 = no guidance)"),
         applies=_guides, off=0.0),
    Axis("cfg_start", int, (0,), _rule(lambda k: k >= 0, "cfg_start must be >= 0"), applies=_guides, off=0),
    Axis("decoder_preset", str, ("default",), lambda x: choice(x, PRESETS, "decoder_preset"), applies=_contrasts,
         off="default"),
    # PCD's decoder knobs, None = the preset's own value (docs/configs.md)
    Axis("plausibility", float | None, check=_in_range("plausibility", 0.0, 1.0, high_open=True),
         applies=_contrasts, contract="token", optional=True, short="plaus"),
    Axis("keep_threshold", float | None, check=_in_range("keep_threshold", 0.0, 1.0), applies=_contrasts,
         contract="sample", optional=True, short="keep"),
    Axis("bandwidth_factor", float | None,
         check=_rule(lambda x: x > 0 and _finite(x), "bandwidth_factor must be a finite number > 0"),
         applies=_contrasts, contract="sample", optional=True, short="bw"),
    Axis("contrast_dims", str | list[int] | None, check=_contrast_dims_name, applies=_contrasts, optional=True,
         short="dims"),
    Axis("pcd_steps", tuple[int, int] | None, check=_pcd_steps, applies=_contrasts, optional=True, short="steps",
         show=lambda v: f"[{v[0]},{v[1]})", parse=tuple),
    Axis("gripper_phase", str | None, check=_gripper_phase, applies=_contrasts, optional=True, short="grip"),
    # bumped with a preset's arithmetic (workers.pcd.build.PRESETS), so old and new arithmetic never pool
    Axis("preset_version", int | None, optional=True, grid=False),
    # 1 is the policy as it runs without PCD (one sampled chunk, LeRobot's own base), for base arms only: PCD and CFG
    # need a spread (orchestrator.config refuses them 1)
    Axis("num_samples", int, (24,), _rule(lambda n: n >= 1, "num_samples must be >= 1"),
         contract="sample", off=0, cell=False),
]


def _plugin_axes() -> list[Axis]:
    """Axes other installed packages declare (entry-point group ``pcd.axes``, each naming an Axis), after
    the project's own: a lab adds an axis without patching this table. Optional ones keep every stored id."""
    found = [ep.load() for ep in entry_points(group="pcd.axes")]
    taken = {a.name for a in AXES}
    for a in found:
        if not isinstance(a, Axis) or a.name in taken:
            raise ValueError(f"entry point pcd.axes: {a!r} is not an Axis, or its name is taken")
        taken.add(a.name)
    return found


AXES.extend(_plugin_axes())


def axis(name: str) -> Axis:
    return next(a for a in AXES if a.name == name)


def grid_axes() -> list[Axis]:
    return [a for a in AXES if a.grid]


def cell_axes() -> list[Axis]:
    """The axes a table's cell groups by, the scene's first (a cell's key: orchestrator.spec.TrialSpec.cell)."""
    return [a for a in AXES if a.cell and not a.scene]


def knob_axes() -> list[Axis]:
    """The axes a cell's setting shows as decoder knobs when set."""
    return [a for a in AXES if a.short]


MAX_TRIALS = 1_000_000  # per sweep: expanding more takes minutes and gigabytes before the first trial runs


def trial_bound(cfg) -> int:
    """The sweep's trial count before trials shared by sub-grids are merged (an upper bound on it: an axis
    for one family contract counts for every policy), cheap to compute: checked before the grid is expanded."""
    total = 0
    for g in cfg.grids:
        per_method = sum(math.prod(len(getattr(g, a.name)) for a in grid_axes()
                                   if not a.scene and a.name != "method" and a.applies(METHODS.get(m)))
                         for m in g.method)
        scenes = math.prod(len(getattr(g, a.name)) for a in grid_axes() if a.scene)
        total += len(g.tasks or cfg.tasks) * len(g.policies or cfg.policies) * scenes * per_method
    return total * cfg.episodes


MEMBERS = ("tasks", "policies")  # Grid fields that are not axes: which of the config's tasks and policies it holds


class _GridBase(BaseModel):
    """One grid of a sweep: every axis is a list of values (their product is the grid), each value checked by
    its axis. Decoder knobs (plausibility ... gripper_phase) are for PCD trials only, None = the preset's own
    value (docs/configs.md)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    # MEMBERS: a sub-grid may hold only some of the config's tasks and policies (None: all of them), so a study
    # can run a different scene list per (task, policy) pair (configs/preregistered/bridge_shift.yaml).
    tasks: list[str] | None = Field(default=None, min_length=1)
    policies: list[str] | None = Field(default=None, min_length=1)

    @field_validator("*")
    @classmethod
    def _check_values(cls, v, info: ValidationInfo):
        check = next((a.check for a in AXES if a.name == info.field_name), None)
        if check is None:
            return v
        return [None if x is None else check(x) for x in v]


def _grid_field(a: Axis):
    return list[a.type], Field(default_factory=lambda: list(a.default), min_length=1)


def build_grid_model() -> type[BaseModel]:
    """The sweep config's Grid model, one list field per grid axis (rebuilt by a test that adds an axis)."""
    return create_model("Grid", __base__=_GridBase, __doc__=_GridBase.__doc__,
                        **{a.name: _grid_field(a) for a in grid_axes()})


Grid = build_grid_model()
