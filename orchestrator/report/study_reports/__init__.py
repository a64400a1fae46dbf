"""The tables that belong to one study kind, the ones RESULTS.md cites: each study kind's module here registers
``tables(store_path) -> {file name: text}``, and ``pcd report`` writes them beside the generic tables when the
store holds a sweep of that kind. The modules are the study's own reading of its store (its arms, its roles, its
endpoint), so a study's report lives with its study kind, not in a one-off script."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from orchestrator.report.study_reports import bridge, positive_control, preregistered
from workers.registry import Registry

STUDY_TABLES: Registry[Callable[[str | Path], dict[str, str]]] = Registry("study report")
STUDY_TABLES.register("bridge")(bridge.tables)
STUDY_TABLES.register("positive_control")(positive_control.tables)
STUDY_TABLES.register("preregistered")(preregistered.tables)


def study_tables(store_path: str | Path, kinds: set[str]) -> dict[str, str]:
    """Every table the store's study kinds own: file name -> text."""
    out: dict[str, str] = {}
    for kind in sorted(kinds):
        if kind in STUDY_TABLES:
            out.update(STUDY_TABLES.get(kind)(store_path))
    return out
