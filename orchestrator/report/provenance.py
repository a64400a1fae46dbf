"""Which code produced each cell: a cell whose trials ran on more than one code version is named, so a
table never silently pools episodes from before and after a change to the decoder or the rollout.

A version is the commit with its dirty flag (workers.provenance); trials finished before the store recorded
provenance count as ``unrecorded``. A cell whose trials are all unrecorded is not flagged: nothing is known
to differ. ``pcd status`` and ``pcd report`` print these lines.
"""

from __future__ import annotations

from collections import Counter, defaultdict

from orchestrator.store import ResultStore
from orchestrator.studies import setting

UNRECORDED = "unrecorded"


def version_label(provenance: dict | None) -> str:
    code = (provenance or {}).get("code") or {}
    if not code.get("commit"):
        return UNRECORDED if provenance is None else "unknown (not a git checkout)"
    return code["commit"][:10] + (" (dirty)" if code.get("dirty") else "")


def mixed_cells(store: ResultStore, sweep: str | None = None, *, current: bool = False) -> list[tuple[str, Counter]]:
    """(cell label, trials per code version) of every cell whose finished trials ran on several versions."""
    provenance = store.provenance(sweep)
    versions: dict[tuple, Counter] = defaultdict(Counter)
    labels: dict[tuple, str] = {}
    for spec, _ in store.results(sweep, current=current):
        versions[spec.cell][version_label(provenance.get(spec.trial_id))] += 1
        labels[spec.cell] = cell_label(spec)
    return [(labels[c], v) for c, v in sorted(versions.items(), key=lambda kv: labels[kv[0]]) if len(v) > 1]


def cell_label(spec) -> str:
    return f"{spec.task}/{spec.shift} {spec.policy_label} {spec.method} {setting(spec)}"


def warning_lines(mixed: list[tuple[str, Counter]]) -> list[str]:
    if not mixed:
        return []
    lines = [f"warning: {len(mixed)} cell(s) mix trials from different code versions (their rates pool them):"]
    lines += [f"  {label}: " + ", ".join(f"{n} on {v}" for v, n in sorted(counts.items()))
              for label, counts in mixed]
    return lines
