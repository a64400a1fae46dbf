"""Scene factors: the training distribution (with a deliberate spurious cue) and its shifts, as data.

A scene is a frozen ``SceneConfig``; a shift is a name and the factors it changes from the training
scenes (``SHIFT_TABLE``: name -> (what changes, {factor: value})), so a shift named in a sweep isolates
the factors it lists. ``python -m workers.simulators.scenes`` prints the table.

**The spurious cue.** A small yellow cylinder (the "marker", never a task object, never named in
the instruction) sits 9 cm to the side of the target in a fraction ``cue_correct`` of the training
episodes (the rest: anywhere). A policy can learn to go to the marker instead of the object; PCD
masks the *objects*, so the masked image still shows the marker and the contrast removes what the
marker alone explains. ``marker_scale=2`` makes it a beacon; ``target_hidden`` leaves the place target
out of the rendered image in that share of episodes (it is still there physically); ``spatial="wide"``
puts the target in any direction from the picked object, so no layout prior says where to carry it.

More shifts come from YAML files (a config's ``shift_files``; the format is ``load_shift_file``'s): the
research record's scenes live in ``experiments/cue_attempts/shifts.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import yaml

from workers.registry import Registry


@dataclass(frozen=True)
class SceneConfig:
    """Raise ``cue_correct`` toward 1 to make the shortcut stronger (a policy then may ignore the
    object entirely, and PCD has nothing to amplify)."""

    brightness: float = 1.0
    table: str = "wood"  # wood | color | checker
    distractors: int = 0
    spatial: str = "train"  # train | unseen | wide
    camera_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # metres added to the camera eye
    cue: bool = True
    cue_correct: float = 0.8
    decoy: bool = False  # a copy of the first stage's place target beside it, not a task object, never masked
    cue_kind: str = "marker"  # marker | tint (the table's flat colour encodes the place target's xy)
    target_color: str | None = None  # repaint the first stage's place target (a tabletop COLORS name)
    marker_scale: float = 1.0  # the marker's radius and height, times the default 1.2 cm / 5 cm
    target_hidden: float = 0.0  # the share of episodes whose place target is not rendered

    def __post_init__(self) -> None:
        if not 0.05 <= self.brightness <= 5:
            raise ValueError(f"brightness must lie in [0.05, 5], got {self.brightness}")
        if self.table not in ("wood", "color", "checker"):
            raise ValueError(f"table must be wood, color or checker, got {self.table!r}")
        if not 0 <= self.distractors <= MAX_DISTRACTORS:
            raise ValueError(f"distractors must lie in [0, {MAX_DISTRACTORS}], got {self.distractors}")
        if self.spatial not in ("train", "unseen", "wide"):
            raise ValueError(f"spatial must be train, unseen or wide, got {self.spatial!r}")
        if self.cue_kind not in ("marker", "tint"):
            raise ValueError(f"cue_kind must be marker or tint, got {self.cue_kind!r}")
        if not 0.5 <= self.marker_scale <= 4:
            raise ValueError(f"marker_scale must lie in [0.5, 4], got {self.marker_scale}")
        if not 0 <= self.cue_correct <= 1:
            raise ValueError(f"cue_correct must lie in [0, 1], got {self.cue_correct}")
        if not 0 <= self.target_hidden <= 1:
            raise ValueError(f"target_hidden must lie in [0, 1], got {self.target_hidden}")


MAX_DISTRACTORS = 5
TRAIN = SceneConfig()
BEACON = {"marker_scale": 2.0}
WIDE_FAINT = {"target_color": "faint", "marker_scale": 2.0, "spatial": "wide"}
SHIFT_TABLE: dict[str, tuple[str, dict]] = {
    "train": ("nothing: the marker lies beside the target in cue_correct (80%) of episodes", {}),
    "cue_broken": ("the marker placed at random (the spurious cue carries no information)", {"cue_correct": 0.0}),
    "dim": ("all lights scaled by 0.35", {"brightness": 0.35}),
    "bright": ("all lights scaled by 1.8", {"brightness": 1.8}),
    "table_color": ("the table a flat colour drawn per episode", {"table": "color"}),
    "table_texture": ("a procedural checker table (two random colours, random scale)", {"table": "checker"}),
    "distractors_few": ("2 extra primitive objects on the table", {"distractors": 2}),
    "distractors_many": ("5 extra primitive objects on the table", {"distractors": 5}),
    "spatial_unseen": ("the target on the side of the picked object never seen in training", {"spatial": "unseen"}),
    "camera": ("the camera eye moved by (5, -6, 4) cm", {"camera_offset": (0.05, -0.06, 0.04)}),
    "beacon": ("the marker a beacon (twice its radius and height), right in 80%", BEACON),
    "beacon_cue_broken": ("the beacon placed at random", {**BEACON, "cue_correct": 0.0}),
    "wide_faint": ("a place target close to the table's colour, the beacon, the wide layout", WIDE_FAINT),
    "wide_faint_cue_broken": ("the wide faint scenes with the beacon placed at random",
                              {**WIDE_FAINT, "cue_correct": 0.0}),
}
SHIFTS: Registry[SceneConfig] = Registry("shift")
_LOADED: dict[str, dict] = {}  # shift file (resolved) -> its rows, so loading one twice is a no-op


def register_shifts(table: dict[str, tuple[str, dict]], source: str = "SHIFT_TABLE") -> None:
    """Register each row as ``replace(TRAIN, **factors)``; a bad factor names the row and the file."""
    fields = set(SceneConfig.__dataclass_fields__)
    for name, (what, factors) in table.items():
        unknown = sorted(set(factors) - fields)
        if unknown:
            raise ValueError(f"{source}: shift {name!r} sets unknown factors {unknown} (known: {sorted(fields)})")
        try:
            scene = replace(TRAIN, **{k: tuple(v) if isinstance(v, list) else v for k, v in factors.items()})
        except (TypeError, ValueError) as e:
            raise ValueError(f"{source}: shift {name!r}: {e}") from None
        SHIFTS.register(name)(scene)
        NOTES[name] = what


def load_shift_file(path: str | Path) -> list[str]:
    """Register the shifts of a YAML file ``{name: {what: "...", factors: {factor: value}}}``; returns
    their names. Loading the same file again does nothing; a name already taken is an error."""

    p = Path(path).resolve()
    if str(p) in _LOADED:
        return list(_LOADED[str(p)])
    if not p.is_file():
        raise FileNotFoundError(f"shift file {path} does not exist")
    rows = yaml.safe_load(p.read_text()) or {}
    if not isinstance(rows, dict) or not all(isinstance(r, dict) and set(r) <= {"what", "factors"}
                                             for r in rows.values()):
        raise ValueError(f"{path}: a shift file maps each name to {{what: ..., factors: {{...}}}}")
    register_shifts({n: (r.get("what", ""), r.get("factors") or {}) for n, r in rows.items()}, source=str(path))
    _LOADED[str(p)] = rows
    return list(rows)


NOTES: dict[str, str] = {}
register_shifts(SHIFT_TABLE)


def table_markdown() -> str:
    rows = [f"| {n} | {NOTES[n]} | {', '.join(f'{k}={v}' for k, v in _factors(n).items()) or '-'} |"
            for n in SHIFTS.names()]
    return "\n".join(["| shift | what changes | factors |", "| --- | --- | --- |", *rows])


def _factors(name: str) -> dict:
    scene = SHIFTS.get(name)
    return {k: getattr(scene, k) for k in SceneConfig.__dataclass_fields__ if getattr(scene, k) != getattr(TRAIN, k)}


if __name__ == "__main__":
    print(table_markdown())
