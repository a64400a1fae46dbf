"""Progress bar with ETA and counts by status (tqdm writes to stderr; the table goes to stdout)."""

from __future__ import annotations

import sys

from tqdm import tqdm


class Progress:
    def __init__(self, total: int, out=sys.stdout):
        self.counts = {"ok": 0, "failed": 0, "retry": 0, "success": 0}
        self.bar = tqdm(total=total, desc="trials", unit="trial", file=sys.stderr, dynamic_ncols=True,
                        mininterval=2.0, disable=False)

    def event(self, kind: str, trial_id: str, info: dict) -> None:
        if kind in ("ok", "failed"):
            self.bar.update(1)
        if kind in self.counts:
            self.counts[kind] += 1
        if kind == "ok" and info.get("success_any"):
            self.counts["success"] += 1
        self.bar.set_postfix(self.counts, refresh=False)

    def close(self) -> None:
        self.bar.close()
