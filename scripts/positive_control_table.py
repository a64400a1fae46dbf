"""The positive control's table for RESULTS.md, as `pcd report` writes it (positive_control_tables.md, and with
``--summary`` positive_control_summary.md): the study kind owns it
(orchestrator/report/study_reports/positive_control.py); this prints it.

    python scripts/positive_control_table.py [--store results/positive_control.sqlite] [--summary]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.report.study_reports import positive_control  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", default=str(ROOT / "results" / "positive_control.sqlite"))
    ap.add_argument("--summary", action="store_true")
    args = ap.parse_args()
    out = positive_control.tables(args.store)
    sys.stdout.write(out["positive_control_summary.md" if args.summary else "positive_control_tables.md"])


if __name__ == "__main__":
    main()
