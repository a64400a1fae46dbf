"""Trial specs: frozen, hashable, serialisable; the id is a hash of the content.

Base and PCD trials of one cell share ``seed`` (paired comparisons): the seed depends on the
episode index only, never on the method.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, fields

METHODS = ("base", "pcd", "cfg")
DECODER_PRESETS = ("default", "reference", "exact")
# The decoder knobs a grid may sweep (None: the preset's own value). They enter a trial's JSON, and so its
# id, only when set, so trials stored before these axes existed keep their ids.
DECODER_AXES = ("plausibility", "keep_threshold", "bandwidth_factor", "contrast_dims", "pcd_steps", "gripper_phase")
# Bumped when a preset's arithmetic changes, so trials run under the old arithmetic are never merged with
# new ones: 2 = the corrected reference (independent token decodes, Octo ddof 0, π0's own preset); exact (the
# paper's formula, no epsilon floor) starts at 1.
PRESET_VERSION = {"reference": 2, "exact": 1}
MASKING_AXES = ("annotator", "tracker", "inpainter", "beta", "strategy")  # what a masked arm multiplies
OPTIONAL = (*DECODER_AXES, "preset_version")


@dataclass(frozen=True)
class TrialSpec:
    task: str
    policy: str
    family: str  # ar | diffusion (from the checkpoint)
    policy_sha: str  # content hash of the weights: ids stay stable wherever the checkout lives
    method: str
    alpha: float
    annotator: str | None  # None for the base method (no masking)
    tracker: str | None
    inpainter: str | None
    beta: float
    strategy: str | None
    decoder_preset: str
    cfg_weight: float  # guidance weight (method cfg only)
    cfg_start: int  # first sampling step that is guided (method cfg only)
    num_samples: int  # N samples per image (sample-based families; 0 for token policies)
    shift: str
    episode: int
    seed: int
    plausibility: float | None = None  # token policies: VCD's cutoff
    keep_threshold: float | None = None  # sample policies: KDE-PM's plausibility
    bandwidth_factor: float | None = None  # sample policies: KDE bandwidth factor
    contrast_dims: str | None = None  # a named set (arm, translation, xy) or "0,2"; None = arm
    pcd_steps: tuple[int, int] | None = None  # [start, stop) env steps where PCD acts; None = every step
    gripper_phase: str | None = None  # open | closed; None = always
    preset_version: int | None = None  # see PRESET_VERSION; None for the default preset and for old trials

    @property
    def trial_id(self) -> str:
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]

    @property
    def cell(self) -> tuple:
        """What a table row groups by: everything but the episode and its seed. The weights' hash is part of
        it, so two checkpoints shipped under one policy name are never pooled."""
        return (self.task, self.shift, self.policy_label, self.policy_sha, self.method, self.alpha, self.cfg_weight,
                self.cfg_start, self.annotator, self.tracker, self.inpainter, self.beta, self.strategy,
                self.decoder_preset, *(getattr(self, a) for a in OPTIONAL))

    @property
    def pairing(self) -> tuple:
        """The base trial this one pairs with has the same pairing: task, scene, weights and seed."""
        return (self.task, self.shift, self.policy, self.policy_sha, self.seed)

    @property
    def weights_tag(self) -> str:
        """How a table tells apart two checkpoints shipped under one policy name: ``@`` and the weights' hash."""
        return f"@{self.policy_sha[:8]}"

    @property
    def policy_label(self) -> str:
        """The policy as tables show it: the synthetic control (#26) says what it is."""
        from workers.policies import CONTROL_FAMILIES

        return f"{self.policy} (synthetic control)" if self.family in CONTROL_FAMILIES else self.policy

    def to_json(self) -> str:
        # A shallow field read, not dataclasses.asdict: every field is a number, a string, None or a tuple of
        # ints, so the JSON (and the id) is the same, and asdict's recursive deep copy was most of the cost
        # of expanding a large grid (a sweep, --dry-run and the store's registration each hash every trial).
        out = {k: v for k in _FIELDS if not ((v := getattr(self, k)) is None and k in OPTIONAL)}
        return json.dumps(out, sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_json(cls, text: str) -> TrialSpec:
        data = json.loads(text)
        if data.get("pcd_steps") is not None:
            data["pcd_steps"] = tuple(data["pcd_steps"])
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"trial spec has unknown fields {sorted(unknown)}")
        return cls(**data)

    def masker_options(self, unit_options: dict | None = None) -> dict:
        """Track2MaskConfig fields for this trial (seeded by the trial's seed); ``unit_options`` maps a
        unit name (sam2, lama, ...) to its options, and each chosen unit gets its own."""
        opts = unit_options or {}
        return {"annotator": self.annotator, "tracker": self.tracker, "inpainter": self.inpainter,
                "beta": self.beta, "strategy": self.strategy, "seed": self.seed,
                "annotator_options": opts.get(self.annotator, {}), "tracker_options": opts.get(self.tracker, {}),
                "inpainter_options": opts.get(self.inpainter, {})}

    @property
    def uses_masker(self) -> bool:
        return self.method in ("pcd", "cfg")


_FIELDS = tuple(f.name for f in fields(TrialSpec))


def decoder_knobs(c) -> str:
    """A trial's (or a cell's) decoder preset and the knobs set on it, in a few characters ("-" for the plain
    default)."""
    parts = [] if c.decoder_preset == "default" else [
        c.decoder_preset if c.preset_version else f"{c.decoder_preset}-v1 (old arithmetic)"]
    for name, short in (("plausibility", "plaus"), ("keep_threshold", "keep"), ("bandwidth_factor", "bw"),
                        ("contrast_dims", "dims"), ("pcd_steps", "steps"), ("gripper_phase", "grip")):
        v = getattr(c, name)
        if v is not None:
            text = f"[{v[0]},{v[1]})" if name == "pcd_steps" else f"{v:g}" if isinstance(v, float) else str(v)
            parts.append(f"{short}={text}")
    return " ".join(parts) or "-"
