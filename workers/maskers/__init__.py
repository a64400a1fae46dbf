"""Masker stages (annotators, trackers, inpainters, post-processing) and the Track2Mask pipeline.

Each module registers its units; the imports below are the whole set (no import magic).
"""

from workers.maskers import track2mask  # noqa: F401  (registers "track2mask")
from workers.maskers.annotators import ANNOTATORS
from workers.maskers.base import MASKERS, MaskResult
from workers.maskers.inpainters import INPAINTERS
from workers.maskers.post import STRATEGIES
from workers.maskers.track2mask import Track2Mask, Track2MaskConfig
from workers.maskers.trackers import TRACKERS

__all__ = ["ANNOTATORS", "INPAINTERS", "MASKERS", "STAGES", "STRATEGIES", "TRACKERS", "MaskResult", "Track2Mask",
           "Track2MaskConfig", "weights_option"]

STAGES = {"annotator": ANNOTATORS, "tracker": TRACKERS, "inpainter": INPAINTERS}  # a trial's masker units


def weights_option(stage: str, unit: str) -> str | None:
    """The ``masker_options`` key that must point at a unit's local weights (None: the unit needs none). A unit
    with weights is heavy: it runs in the masker actor, which a GPU node can host, not in the simulator
    worker's process."""
    return STAGES[stage].capabilities(unit).get("weights")
