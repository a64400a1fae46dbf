"""The pre-registered Bridge shift study's tables (#43; configs/preregistered/bridge_shift.md), from its store.

    python scripts/bridge_shift_table.py [--store results/bridge_shift.sqlite] [--train-store results/bridge.sqlite]

Every figure is what the pre-registration fixes:
1. progress: finished trials per arm, and the re-run base against the stored base of results/bridge.sqlite,
   seed by seed (the selection read the stored base; the pairs here use the re-run only);
2. per arm, pooled over every selected cell: the paired difference in any-step success (Newcombe's paired
   95% interval over the pairs, and a cluster-bootstrap 95% interval over (cell, placement) units), the
   exact sign test over the units (won / lost, ties dropped), the verdict, and the final-step difference;
3. per shift, pooled over tasks and policies: the sign test over that shift's units, Holm over the shifts;
4. per cell: exact McNemar on the paired seeds, Holm over the cells, the placement sign test, and the
   recovered share (PCD - base on the shift) / (training base - base on the shift);
5. the pooled recovered share with its 95% bootstrap interval (placements resampled within each cell);
6. the mechanism per cell and arm (orchestrator.report.cells.mechanism).

A unit is a (cell, placement): seed k is SIMPLER's placement k mod 24, so seeds on one placement repeat it.
A partial run prints what it has and says so (the sweep is episode-major: every cell grows together).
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

EPISODES = 24  # placements per Bridge task (workers.simulators.tasks.simpler.simpler_episode)
SEEDS = 100
RESAMPLES = 10_000
PRIMARY = ("PCD α=0.2 exact", "PCD α=0.2 exact placebo")


def arm_of(spec) -> str:
    from orchestrator.studies import STUDIES

    return STUDIES.get("bridge_shift").x_of(spec)


def paired(results) -> dict:
    """arm -> cell (task, policy, shift) -> seed -> (base result, arm result), on the seeds both finished."""
    base = {(s.task, s.policy, s.shift, s.seed): r for s, r in results if s.method == "base"}
    out: dict = defaultdict(lambda: defaultdict(dict))
    for s, r in results:
        b = base.get((s.task, s.policy, s.shift, s.seed))
        if s.method == "pcd" and b is not None:
            out[arm_of(s)][(s.task, s.policy, s.shift)][s.seed] = (b, r)
    return out


def units(cells: dict, metric: str = "success_any") -> dict:
    """(cell, placement) -> [arm successes, base successes, pairs]."""
    out: dict = defaultdict(lambda: [0, 0, 0])
    for cell, seeds in cells.items():
        for seed, (b, r) in seeds.items():
            u = out[(cell, seed % EPISODES)]
            u[0] += bool(r[metric])
            u[1] += bool(b[metric])
            u[2] += 1
    return out


def sign_test(unit_counts) -> tuple[int, int, float]:
    """(units won, units lost, exact two-sided sign-test p; ties dropped)."""
    from scipy.stats import binomtest

    won = sum(a > b for a, b, _ in unit_counts)
    lost = sum(a < b for a, b, _ in unit_counts)
    return won, lost, (binomtest(won, won + lost).pvalue if won + lost else 1.0)


def cluster_interval(unit_counts, seed: int = 0) -> tuple[float, float]:
    """95% percentile interval of the pooled paired difference, resampling units with replacement."""
    u = np.array(unit_counts, dtype=float)
    if len(u) < 2:
        return float("nan"), float("nan")
    idx = np.random.default_rng(seed).integers(0, len(u), size=(RESAMPLES, len(u)))
    diffs = (u[idx, 0] - u[idx, 1]).sum(axis=1) / u[idx, 2].sum(axis=1)
    return float(np.quantile(diffs, 0.025)), float(np.quantile(diffs, 0.975))


def pooled(cells: dict) -> dict:
    from orchestrator.report.stats import paired_difference

    every = [(b, r) for seeds in cells.values() for b, r in seeds.values()]
    any_pairs = [(bool(b["success_any"]), bool(r["success_any"])) for b, r in every]
    final = [(bool(b["success_final"]), bool(r["success_final"])) for b, r in every]
    counts = list(units(cells).values())
    won, lost, p = sign_test(counts)
    low, high = cluster_interval(counts)
    return dict(diff=paired_difference(any_pairs), final=paired_difference(final), won=won, lost=lost, p=p,
                boot=(low, high), units=len(counts), cells=len(cells))


def verdict(c: dict) -> str:
    if c["p"] < 0.05:
        return "PCD helps under these shifts" if c["diff"].diff > 0 else "PCD hurts under these shifts"
    return "no detectable effect"


def train_base(train_results) -> dict:
    """(task, policy) -> seed -> success on the training scenes (the stored base, seeds 0-99)."""
    out: dict = defaultdict(dict)
    for s, r in train_results:
        if s.method == "base" and s.shift == "train" and s.seed < SEEDS:
            out[(s.task, s.policy)][s.seed] = bool(r["success_any"])
    return out


def recovered(cells: dict, train: dict) -> dict:
    """Per cell and pooled: (arm - base) / (train - base), rates on the paired seeds (train on its own seeds);
    the pooled share's 95% interval resamples each cell's placements (with their seeds) within the cell."""
    per_cell, parts = {}, []
    for cell, seeds in sorted(cells.items()):
        t = train.get(cell[:2], {})
        place = np.zeros((EPISODES, 5))  # arm successes, base successes, pairs, train successes, train seeds
        for seed, (b, r) in seeds.items():
            place[seed % EPISODES, :3] += (bool(r["success_any"]), bool(b["success_any"]), 1)
        for seed, ok in t.items():
            place[seed % EPISODES, 3:] += (ok, 1)
        arm, base, n, tr, tn = place.sum(axis=0)
        cost = tr / tn - base / n if n and tn else float("nan")
        per_cell[cell] = (arm - base) / n / cost if n and cost > 0 else float("nan")
        parts.append(place)
    if not parts:
        return {"cells": per_cell, "pooled": float("nan"), "interval": (float("nan"), float("nan"))}

    def share(places: list[np.ndarray]) -> np.ndarray:  # each [..., EPISODES, 5] -> pooled share [...]
        gain = sum((p[..., 0].sum(-1) - p[..., 1].sum(-1)) / p[..., 2].sum(-1) for p in places)
        cost = sum(p[..., 3].sum(-1) / p[..., 4].sum(-1) - p[..., 1].sum(-1) / p[..., 2].sum(-1) for p in places)
        return gain / cost

    rng = np.random.default_rng(0)
    drawn = [p[rng.integers(0, EPISODES, size=(RESAMPLES, EPISODES))] for p in parts]
    with np.errstate(invalid="ignore", divide="ignore"):
        boot = share(drawn)
        point = float(share(parts))
    boot = boot[np.isfinite(boot)]
    interval = (float(np.quantile(boot, 0.025)), float(np.quantile(boot, 0.975))) if len(boot) else (np.nan, np.nan)
    return {"cells": per_cell, "pooled": point, "interval": interval}


def _pts(d) -> str:
    return f"{100 * d.diff:+.1f} [{100 * d.low:+.1f}, {100 * d.high:+.1f}]"


def _share(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{100 * x:+.0f}%"


def pooled_table(arms: dict, train: dict) -> list[str]:
    rows = ["| arm | cells | pairs | units | paired diff, points [Newcombe 95%] | cluster bootstrap 95% | "
            "units won / lost (sign p) | verdict | final-step diff | recovered share [95%] |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for arm in sorted(arms, key=lambda a: (a not in PRIMARY, a)):
        c, rec = pooled(arms[arm]), recovered(arms[arm], train)
        lo, hi = c["boot"]
        rows.append(f"| {arm} | {c['cells']} | {c['diff'].n} | {c['units']} | {_pts(c['diff'])} | "
                    f"[{100 * lo:+.1f}, {100 * hi:+.1f}] | {c['won']} / {c['lost']} ({c['p']:.2g}) | {verdict(c)} | "
                    f"{_pts(c['final'])} | {_share(rec['pooled'])} [{_share(rec['interval'][0])}, "
                    f"{_share(rec['interval'][1])}] |")
    return rows


def shift_table(arms: dict) -> list[str]:
    from orchestrator.report.stats import holm

    rows = ["| arm | shift | cells | pairs | paired diff, points [95%] | units won / lost | sign p | Holm p (shifts) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for arm in sorted(arms, key=lambda a: (a not in PRIMARY, a)):
        by_shift: dict = defaultdict(dict)
        for cell, seeds in arms[arm].items():
            by_shift[cell[2]][cell] = seeds
        shifts = sorted(by_shift)
        stats = [pooled(by_shift[s]) for s in shifts]
        for s, c, h in zip(shifts, stats, holm([c["p"] for c in stats]), strict=True):
            rows.append(f"| {arm} | {s} | {c['cells']} | {c['diff'].n} | {_pts(c['diff'])} | {c['won']} / {c['lost']} "
                        f"| {c['p']:.2g} | {h:.2g} |")
    return rows


def cell_table(arms: dict, train: dict) -> list[str]:
    from orchestrator.report.stats import holm, mcnemar_p, paired_difference

    rows = ["| arm | task | policy | shift | pairs | success (arm vs base) | paired diff, points [95%] | McNemar p | "
            "Holm p (cells) | placements won / lost (sign p) | recovered share |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for arm in sorted(arms, key=lambda a: (a not in PRIMARY, a)):
        cells = sorted(arms[arm])
        pairs = {c: [(bool(b["success_any"]), bool(r["success_any"])) for b, r in arms[arm][c].values()] for c in cells}
        ps = [mcnemar_p(pairs[c]) for c in cells]
        rec = recovered(arms[arm], train)["cells"]
        for c, p, h in zip(cells, ps, holm(ps), strict=True):
            d = paired_difference(pairs[c])
            won, lost, sp = sign_test(list(units({c: arms[arm][c]}).values()))
            rate = sum(y for _, y in pairs[c]) / d.n
            base = sum(x for x, _ in pairs[c]) / d.n
            rows.append(f"| {arm} | {c[0]} | {c[1]} | {c[2]} | {d.n} | {100 * rate:.0f}% vs {100 * base:.0f}% | "
                        f"{_pts(d)} | {p:.2g} | {h:.2g} | {won} / {lost} ({sp:.2g}) | {_share(rec[c])} |")
    return rows


def agreement(results, stored) -> list[str]:
    """The re-run base against the stored base of the same trial (same spec, so the same trial id)."""
    old = {(s.task, s.policy, s.policy_sha, s.shift, s.seed): bool(r["success_any"]) for s, r in stored
           if s.method == "base"}
    cells: dict = defaultdict(lambda: [0, 0, 0, 0])  # seeds compared, agree, stored successes, re-run successes
    for s, r in results:
        key = (s.task, s.policy, s.policy_sha, s.shift, s.seed)
        if s.method == "base" and key in old:
            c = cells[(s.task, s.policy, s.shift)]
            c[0] += 1
            c[1] += old[key] == bool(r["success_any"])
            c[2] += old[key]
            c[3] += bool(r["success_any"])
    total = [sum(c[i] for c in cells.values()) for i in range(4)]
    rows = [f"The re-run base agrees with the stored base on {total[1]} of {total[0]} seeds "
            f"({100 * total[1] / max(total[0], 1):.1f}%); successes stored {total[2]}, re-run {total[3]}.", "",
            "| task | policy | shift | seeds | agree | stored successes | re-run successes |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    rows += [f"| {k[0]} | {k[1]} | {k[2]} | {c[0]} | {c[1]} | {c[2]} | {c[3]} |" for k, c in sorted(cells.items())]
    return rows


def mechanism_table(results, pooled: bool = False) -> list[str]:
    """Per cell and arm, or (``pooled``) per arm over every cell: cells.mechanism's means over the trials."""
    from orchestrator.report.cells import mechanism

    groups: dict = defaultdict(list)
    for s, r in results:
        cell = ("all", "all", "all") if pooled else (s.task, s.policy, s.shift)
        groups[(*cell, "base" if s.method == "base" else arm_of(s))].append(r)
    rows = ["| task | policy | shift | arm | trials | grasped | held at end | closest gripper-object (cm) | "
            "final object-target (cm) | \\|PCD - base\\| translation mean / p90 | safeguards (share of steps) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for key in sorted(groups, key=lambda k: (k[:3], k[3] != "base", k[3])):
        m = mechanism(groups[key])
        if m is None:
            continue
        dev = "-" if m["dev_translation_mean"] is None else \
            f"{m['dev_translation_mean']:.4f} / {m['dev_translation_p90']:.4f}"
        by = "-" if m["fallback_by"] is None else \
            (", ".join(f"{k} {100 * v:.1f}%" for k, v in m["fallback_by"].items()) or "none")
        target = "-" if m["final_target_m"] is None else f"{100 * m['final_target_m']:.1f}"
        rows.append(f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | {m['trials']} | {100 * m['grasped']:.0f}% | "
                    f"{100 * m['held_at_end']:.0f}% | {100 * m['closest_gripper_m']:.1f} | {target} | {dev} | {by} |")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", default=str(ROOT / "results" / "bridge_shift.sqlite"))
    ap.add_argument("--train-store", default=str(ROOT / "results" / "bridge.sqlite"),
                    help="the Bridge study's store: the training scenes' base, and the stored base to compare")
    ap.add_argument("--config", default=str(ROOT / "configs" / "preregistered" / "bridge_shift.yaml"))
    ap.add_argument("--mechanism", action="store_true", help="also print the mechanism per cell and arm")
    args = ap.parse_args()
    from bridge_table import by_checkpoint

    from orchestrator.store import ResultStore

    store = ResultStore(args.store, readonly=True)
    results = by_checkpoint(store.results("bridge_shift"), args.config, every=False)
    store.close()
    stored = ResultStore(args.train_store, readonly=True)
    trained = by_checkpoint(stored.results("study_bridge"), str(ROOT / "configs" / "studies" / "bridge.yaml"),
                            every=False)
    stored.close()
    arms, train = paired(results), train_base(trained)
    counts: dict = defaultdict(int)
    for s, _ in results:
        counts["base" if s.method == "base" else arm_of(s)] += 1
    import yaml

    cfg = yaml.safe_load(Path(args.config).read_text())
    selected = sum(len(g["shift"]) for g in cfg["subgrids"] if "base" in g["method"])  # the primary sub-grids' cells
    complete = all(len(arms.get(a, {})) == selected and all(len(s) == cfg["episodes"] for s in arms[a].values())
                   for a in PRIMARY)
    print("Finished trials: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) +
          ("" if complete else ".  INTERIM: the primary arms are not complete; no verdict is final."))
    print()
    print("\n".join(agreement(results, trained)))
    print("\nPer arm, pooled over the selected cells (any-step success; units: (cell, placement)):\n")
    print("\n".join(pooled_table(arms, train)))
    print("\nPer shift, pooled over tasks and policies (Holm over the shifts, per arm):\n")
    print("\n".join(shift_table(arms)))
    print("\nPer cell (Holm over the cells, per arm):\n")
    print("\n".join(cell_table(arms, train)))
    print("\nThe mechanism per arm, pooled over the cells (means over the trials):\n")
    print("\n".join(mechanism_table(results, pooled=True)))
    if args.mechanism:
        print("\nThe mechanism per cell and arm (means over the trials):\n")
        print("\n".join(mechanism_table(results)))


if __name__ == "__main__":
    main()
