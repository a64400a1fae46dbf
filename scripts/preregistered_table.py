"""The pre-registered test's table for RESULTS.md, as `pcd report` writes it (preregistered_tables.md): the
study kind owns it (orchestrator/report/study_reports/preregistered.py); this prints it.

    python scripts/preregistered_table.py [--store results/preregistered.sqlite]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.report.study_reports import preregistered  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", default=str(ROOT / "results" / "preregistered.sqlite"))
    sys.stdout.write(preregistered.tables(ap.parse_args().store)["preregistered_tables.md"])


if __name__ == "__main__":
    main()
