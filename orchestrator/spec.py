"""Trial specs: frozen, hashable, serialisable; the id is a hash of the content.

Base and PCD trials of one cell share ``seed`` (paired comparisons): the seed depends on the
episode index only, never on the method.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass

METHODS = ("base", "pcd", "cfg")
DECODER_PRESETS = ("default", "reference")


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

    @property
    def trial_id(self) -> str:
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]

    @property
    def cell(self) -> tuple:
        """What a table row groups by: everything but the episode and its seed."""
        return (self.task, self.shift, self.policy, self.method, self.alpha, self.cfg_weight, self.cfg_start,
                self.annotator, self.tracker, self.inpainter, self.beta, self.strategy, self.decoder_preset)

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_json(cls, text: str) -> TrialSpec:
        return cls(**json.loads(text))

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

    def decoder(self):
        """The decoding config the policy replica applies: token contrast or sample decoding."""
        from workers.pcd import KDEConfig, TokenContrastConfig
        from workers.pcd.sample_agent import SampleDecoding

        alpha = self.alpha if self.method == "pcd" else 0.0
        if self.family == "ar":
            if self.decoder_preset == "reference":
                return TokenContrastConfig.reference(alpha=alpha)
            return TokenContrastConfig(alpha=alpha)
        kde = KDEConfig.reference_octo(alpha=alpha) if self.decoder_preset == "reference" else KDEConfig(alpha=alpha)
        return SampleDecoding(kde=kde, num_samples=self.num_samples, seed=self.seed,
                              cfg_weight=self.cfg_weight if self.method == "cfg" else 0.0, cfg_start=self.cfg_start)
