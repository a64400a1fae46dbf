"""The SIMPLER Bridge study's tables for RESULTS.md, as `pcd report` writes them (bridge_tables.md, and with
``--summary`` bridge_summary.md): the study kind owns them (orchestrator/report/study_reports/bridge.py, which
says what each table holds); this prints them.

    python scripts/bridge_table.py [--store results/bridge.sqlite] [--summary] [--every-checkpoint]

``--every-checkpoint`` tables every trial in the store instead of the sweep's, each policy named with its weights
hash, so the trials of an earlier checkpoint under the same policy name (the retrained sample policies) are
listed apart.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.report.study_reports import bridge  # noqa: E402
from orchestrator.report.study_reports.bridge import by_checkpoint  # noqa: E402, F401 (the shift study's scripts)
from orchestrator.store import ResultStore  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", default=str(ROOT / "results" / "bridge.sqlite"))
    ap.add_argument("--config", default=str(ROOT / "configs" / "studies" / "bridge.yaml"),
                    help="with --every-checkpoint: the study config (its checkpoints)")
    ap.add_argument("--every-checkpoint", action="store_true",
                    help="every checkpoint's trials, each policy named with its weights hash")
    ap.add_argument("--summary", action="store_true",
                    help="one row per task and policy: base, then each arm's difference, Holm p and sign test")
    args = ap.parse_args()
    if args.every_checkpoint:
        store = ResultStore(args.store, readonly=True)
        out = bridge.render(by_checkpoint(store.results(), args.config, every=True))
        store.close()
    else:
        out = bridge.tables(args.store)
    sys.stdout.write(out["bridge_summary.md" if args.summary else "bridge_tables.md"])

if __name__ == "__main__":
    main()
