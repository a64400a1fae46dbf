"""Trial specs: frozen, hashable, serialisable; the id is a hash of the content.

A spec's fields are who runs where (task, policy, family, the weights' hash), one field per axis of
orchestrator.axes (its declaration is the field's), and the episode with its seed. Base and PCD trials of
one cell share ``seed`` (paired comparisons): the seed depends on the episode index only, never on the method.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import field, fields, make_dataclass
from functools import cached_property

from orchestrator.axes import AXES, cell_axes, knob_axes
from orchestrator.methods import method_of
from workers.policies.families import CONTROL_FAMILIES

IDENTITY = (("task", str), ("policy", str),
            ("family", str),  # ar | diffusion | flow | ... (from the checkpoint)
            ("policy_sha", str))  # content hash of the weights: ids stay stable wherever the checkout lives
EPISODE = (("episode", int), ("seed", int))
OPTIONAL = tuple(a.name for a in AXES if a.optional)  # in a trial's JSON only when set
_SCENE = tuple(a.name for a in AXES if a.scene)
_CELL = tuple(a.name for a in cell_axes())
_PARSE = {a.name: a.parse for a in AXES if a.parse}


class _Spec:
    """What every trial spec does; its fields come from the axis table (see TrialSpec below)."""

    @cached_property
    def trial_id(self) -> str:
        """Hashed once per spec (a frozen dataclass: its fields never change under it); a grid's expansion, the
        store's registration and the scheduler all ask for it."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]

    @property
    def cell(self) -> tuple:
        """What a table row groups by: the task and scene, the policy and its weights' hash (two checkpoints
        shipped under one policy name are never pooled) and every axis declared part of a cell."""
        return (self.task, *(getattr(self, a) for a in _SCENE), self.policy_label, self.policy_sha,
                *(getattr(self, a) for a in _CELL))

    @property
    def pairing(self) -> tuple:
        """The base trial this one pairs with has the same pairing: task, scene, weights and seed."""
        return (self.task, *(getattr(self, a) for a in _SCENE), self.policy, self.policy_sha, self.seed)

    @property
    def weights_tag(self) -> str:
        """How a table tells apart two checkpoints shipped under one policy name: ``@`` and the weights' hash."""
        return f"@{self.policy_sha[:8]}"

    @property
    def policy_label(self) -> str:
        """The policy as tables show it: the synthetic control says what it is."""
        return f"{self.policy} (synthetic control)" if self.family in CONTROL_FAMILIES else self.policy

    @property
    def uses_masker(self) -> bool:
        return method_of(self).masks

    def to_json(self) -> str:
        # A shallow field read, not dataclasses.asdict: every field is a number, a string, None or a tuple of
        # ints, so the JSON (and the id) is the same, and asdict's recursive deep copy was most of the cost
        # of expanding a large grid (a sweep, --dry-run and the store's registration each hash every trial).
        out = {k: v for k in self._fields if not ((v := getattr(self, k)) is None and k in OPTIONAL)}
        return json.dumps(out, sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_json(cls, text: str):
        data = json.loads(text)
        for name, parse in _PARSE.items():
            if data.get(name) is not None:
                data[name] = parse(data[name])
        unknown = set(data) - set(cls._fields)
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


def _spec_fields() -> list[tuple]:
    """The dataclass fields: identity, the required axes, the episode, then the optional axes (default None)."""
    required = [(a.name, a.type) for a in AXES if not a.optional]
    optional = [(a.name, a.type, field(default=None)) for a in AXES if a.optional]
    return [*IDENTITY, *required, *EPISODE, *optional]


TrialSpec = make_dataclass("TrialSpec", _spec_fields(), bases=(_Spec,), frozen=True)
TrialSpec.__module__ = __name__  # so a pickled spec (Ray sends them to workers) finds its class
TrialSpec.__doc__ = "One trial: " + __doc__.split("\n\n")[1]
TrialSpec._fields = tuple(f.name for f in fields(TrialSpec))


def decoder_knobs(c) -> str:
    """A trial's (or a cell's) decoder preset and the knobs set on it, in a few characters ("-" for the plain
    default)."""
    parts = [] if c.decoder_preset == "default" else [
        c.decoder_preset if c.preset_version else f"{c.decoder_preset}-v1 (old arithmetic)"]
    for a in knob_axes():
        v = getattr(c, a.name, None)
        if v is not None:
            parts.append(f"{a.short}={a.show(v)}")
    return " ".join(parts) or "-"
