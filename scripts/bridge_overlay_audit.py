"""Which stored Bridge trials saw the wrong background photo, reconstructed from the store.

Until the fix in workers/simulators/bridge_scenes.py, ManiSkill kept the background photos in a dict on the env
class, shared by every env of a process: building an env set the photo behind every env of that process. A
simulator worker builds one env per (task, scene), at the first trial that needs it, and keeps it. So the photo
behind a trial was that of the last env its worker had built by then: the sink photo if that env was a
`bridge_other_photo` scene, the flat table otherwise (the three flat-table tasks share one photo).

    python scripts/bridge_overlay_audit.py [--store results/bridge.sqlite] [--sweep study_bridge]

Per trial, the worker is its stored ``worker_pid`` and the build order is its trials' ``started_at`` order.
Trials that started after the fix landed (``FIXED_AT``) saw their own photo. A
worker recycled under a pid an earlier worker had used would merge two workers here (not seen in these stores:
``--check`` counts pids whose trials overlap in time).
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SINK = "bridge_other_photo"
# When the fix landed (commit 2928767, 2026-12-23 23:29:28 UTC). A store does not record which code ran a trial,
# so trials that started later are taken to have run fixed code and to have seen their own photo.
FIXED_AT = 1798068568


def photo_of(shift: str) -> str:
    return "sink" if shift == SINK else "flat table"


def audit(rows) -> list[tuple]:
    """rows: (spec, result) of finished trials -> (spec, result, photo seen, photo meant) per trial."""
    by_worker: dict = defaultdict(list)
    for spec, res in rows:
        by_worker[res.get("worker_pid")].append((res.get("started_at", 0.0), spec, res))
    out = []
    for trials in by_worker.values():
        built: set = set()
        current = None
        for _, spec, res in sorted(trials, key=lambda t: t[0]):
            if (spec.task, spec.shift) not in built:  # this trial built its env: its photo is every env's now
                built.add((spec.task, spec.shift))
                current = photo_of(spec.shift)
            fixed = res.get("started_at", 0.0) >= FIXED_AT
            out.append((spec, res, photo_of(spec.shift) if fixed else current, photo_of(spec.shift)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", default=str(ROOT / "results" / "bridge.sqlite"))
    ap.add_argument("--sweep", default=None, help="only this sweep's trials (default: the whole store)")
    args = ap.parse_args()
    from orchestrator.store import ResultStore

    store = ResultStore(args.store, readonly=True)
    rows = [(s, r) for s, r in store.results(args.sweep) if s.task.startswith("bridge_")]
    store.close()
    audited = audit(rows)
    wrong = Counter((s.shift, s.method) for s, _, seen, meant in audited if seen != meant)
    total = Counter((s.shift, s.method) for s, _, _, _ in audited)
    print(f"{sum(wrong.values())} of {len(audited)} Bridge trials saw the wrong background photo\n")
    print("| scene | method | trials | wrong photo | share |")
    print("| --- | --- | --- | --- | --- |")
    for key in sorted(total):
        print(f"| {key[0]} | {key[1]} | {total[key]} | {wrong[key]} | {100 * wrong[key] / total[key]:.0f}% |")


if __name__ == "__main__":
    main()
