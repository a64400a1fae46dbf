"""The pre-registered LeRobot study's tables (configs/preregistered/lerobot_authors.md), from its two stores.

    python scripts/lerobot_authors_table.py [--store results/lerobot_authors.sqlite]
                                            [--base1-store results/lerobot_authors_base1.sqlite]

What the pre-registration fixes, nothing else:
1. per cell (task, policy, shift, chunk_execution): each arm against each base, paired on the shared seeds: the
   difference in any-step success in points with Newcombe's paired 95% interval and the exact McNemar p, Holm
   over the primary cells (the 50-demonstration policies, chunks of 16); on Bridge cells the exact sign test over
   placements (seed k is placement k mod 24) beside it;
2. pooled over the primary cells, per arm and base: the paired difference, McNemar, and the verdict;
3. 50 against 300 demonstrations, per task: PCD's difference at 50 minus at 300 (against LeRobot's own base),
   with a 95% bootstrap interval over units (seeds; (cell, placement) on Bridge), 10,000 resamples, seed 0;
4. re-planning: the chunk_execution 1 cell beside the same cell at 16.
The arms: "PCD" (annotator gt), "placebo" (annotator placebo), "base24" (the mode of 24 samples), against
"base1" (LeRobot's own: one sampled chunk, from the second store) and "base24". A partial run prints what it has.
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

PLACEMENTS = 24  # SIMPLER's Bridge placements per task
RESAMPLES = 10_000
ARMS = ("PCD", "placebo", "base24")
BASES = ("base1", "base24")


def arm(spec) -> str:
    if spec.method == "base":
        return "base1" if spec.num_samples == 1 else "base24"
    return "placebo" if spec.annotator == "placebo" else "PCD"


def cell_of(spec) -> tuple:
    return spec.task, spec.policy, spec.shift, spec.chunk_execution


def by_arm(results) -> dict:
    """arm -> cell -> seed -> any-step success."""
    out: dict = defaultdict(lambda: defaultdict(dict))
    for spec, result in results:
        out[arm(spec)][cell_of(spec)][spec.seed] = bool(result["success_any"])
    return out


def pairs(arms: dict, name: str, base: str, cell: tuple) -> list[tuple[bool, bool]]:
    """(base, arm) outcomes on the seeds both finished."""
    a, b = arms.get(name, {}).get(cell, {}), arms.get(base, {}).get(cell, {})
    return [(b[s], a[s]) for s in sorted(a.keys() & b.keys())]


def sign_test(cell: tuple, arms: dict, name: str, base: str) -> tuple[int, int, float]:
    """Placements the arm wins / loses against the base (ties dropped), and the exact two-sided p: the Bridge shift
    study's sign test (scripts/bridge_shift_table.py) over this cell's placements."""
    from bridge_shift_table import sign_test as units_sign_test

    a, b = arms.get(name, {}).get(cell, {}), arms.get(base, {}).get(cell, {})
    per: dict = defaultdict(lambda: [0, 0, 0])
    for s in a.keys() & b.keys():
        u = per[s % PLACEMENTS]
        u[0], u[1], u[2] = u[0] + a[s], u[1] + b[s], u[2] + 1
    return units_sign_test(list(per.values()))


def primary(cell: tuple) -> bool:
    return cell[1].endswith("_50") and cell[3] == 16


def cell_rows(arms: dict) -> list[str]:
    from orchestrator.report.stats import holm, mcnemar_p, paired_difference

    cells = sorted({c for a in arms.values() for c in a}, key=lambda c: (not primary(c), c))
    rows = ["| task | policy | shift | chunk | arm | vs | pairs | arm - base, points [95% CI] | McNemar p | Holm p "
            "(primary) | placements won / lost, p |", "| " + " | ".join(["---"] * 11) + " |"]
    for name in ARMS:
        for base in BASES:
            if name == base:
                continue
            found = [(c, pairs(arms, name, base, c)) for c in cells]
            found = [(c, p) for c, p in found if p]
            ps = [mcnemar_p(p) for _, p in found]
            adjusted = dict(zip([c for c, _ in found if primary(c)],
                                holm([q for (c, _), q in zip(found, ps, strict=True) if primary(c)]), strict=True))
            for (c, p), q in zip(found, ps, strict=True):
                d = paired_difference(p)
                sign = "-"
                if c[0].startswith("bridge_"):
                    won, lost, sp = sign_test(c, arms, name, base)
                    sign = f"{won} / {lost}, {sp:.3g}"
                holm_p = f"{adjusted[c]:.3g}" if c in adjusted else "-"
                rows.append(f"| {c[0]} | {c[1]} | {c[2]} | {c[3]} | {name} | {base} | {len(p)} | "
                            f"{100 * d.diff:+.1f} [{100 * d.low:+.1f}, {100 * d.high:+.1f}] | {q:.3g} | {holm_p} | "
                            f"{sign} |")
    return rows


def pooled_rows(arms: dict) -> list[str]:
    from orchestrator.report.stats import mcnemar_p, paired_difference

    rows = ["| arm | vs | cells | pairs | arm - base, points [95% CI] | McNemar p | verdict |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for name in ARMS:
        for base in BASES:
            if name == base:
                continue
            cells = [c for c in arms.get(name, {}) if primary(c)]
            every = [x for c in cells for x in pairs(arms, name, base, c)]
            if not every:
                continue
            d, p = paired_difference(every), mcnemar_p(every)
            verdict = ("PCD helps in the authors' setting" if d.diff > 0 else "PCD hurts") if p < 0.05 \
                else f"no detectable effect ({100 * d.low:+.1f} to {100 * d.high:+.1f} points)"
            rows.append(f"| {name} | {base} | {len(cells)} | {len(every)} | {100 * d.diff:+.1f} "
                        f"[{100 * d.low:+.1f}, {100 * d.high:+.1f}] | {p:.3g} | {verdict} |")
    return rows


def data_rows(arms: dict, seed: int = 0) -> list[str]:
    """Per task: PCD - base1 at 50 demonstrations minus at 300, with a bootstrap interval over units."""
    rows = ["| task | at 50, points | at 300, points | 50 - 300 [95% bootstrap CI] | units |",
            "| --- | --- | --- | --- | --- |"]
    tasks = sorted({c[0] for c in arms.get("PCD", {})})
    for task in tasks:
        per = {}
        for n in ("50", "300"):
            units: dict = defaultdict(lambda: [0, 0, 0])
            for c in arms.get("PCD", {}):
                if c[0] == task and c[1].endswith(f"_{n}") and c[3] == 16:
                    a, b = arms["PCD"][c], arms.get("base1", {}).get(c, {})
                    for s in a.keys() & b.keys():
                        u = units[(c, s % PLACEMENTS if task.startswith("bridge_") else s)]
                        u[0] += a[s]
                        u[1] += b[s]
                        u[2] += 1
            per[n] = np.array(list(units.values()), dtype=float).reshape(-1, 3)
        if not all(len(u) for u in per.values()):
            continue
        rng = np.random.default_rng(seed)

        def diff(u, idx=None):
            u = u if idx is None else u[idx]
            return (u[..., 0] - u[..., 1]).sum(-1) / u[..., 2].sum(-1)

        boot = (diff(per["50"], rng.integers(0, len(per["50"]), (RESAMPLES, len(per["50"])))) -
                diff(per["300"], rng.integers(0, len(per["300"]), (RESAMPLES, len(per["300"])))))
        d50, d300 = diff(per["50"]), diff(per["300"])
        rows.append(f"| {task} | {100 * d50:+.1f} | {100 * d300:+.1f} | {100 * (d50 - d300):+.1f} "
                    f"[{100 * np.quantile(boot, 0.025):+.1f}, {100 * np.quantile(boot, 0.975):+.1f}] | "
                    f"{len(per['50'])} / {len(per['300'])} |")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", default=str(ROOT / "results" / "lerobot_authors.sqlite"))
    ap.add_argument("--base1-store", default=str(ROOT / "results" / "lerobot_authors_base1.sqlite"))
    args = ap.parse_args()
    from orchestrator.store import ResultStore

    results = []
    for path, sweep in ((args.store, "lerobot_authors"), (args.base1_store, "lerobot_authors_base1")):
        if Path(path).is_file():
            store = ResultStore(path, readonly=True)
            results += store.results(sweep)
            store.close()
    arms = by_arm(results)
    counts = {a: sum(len(s) for s in cells.values()) for a, cells in sorted(arms.items())}
    print("Finished trials: " + ", ".join(f"{a} {n}" for a, n in counts.items()))
    print("\nPooled over the primary cells (any-step success):\n\n" + "\n".join(pooled_rows(arms)))
    print("\nPer cell (Holm over the primary cells, per arm and base):\n\n" + "\n".join(cell_rows(arms)))
    print("\n50 against 300 demonstrations (PCD - LeRobot's own base):\n\n" + "\n".join(data_rows(arms)))


if __name__ == "__main__":
    main()
