"""Masker stages. Each module registers itself in MASKERS; the list below is the whole set."""

from workers.maskers import gt  # noqa: F401  (registers "gt")
from workers.maskers.base import MASKERS, MaskResult

__all__ = ["MASKERS", "MaskResult"]
