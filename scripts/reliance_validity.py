"""Does the reliance check predict closed-loop outcomes? (#27, "The reliance check")

    python scripts/reliance_validity.py [experiments/cue_attempts/results.sqlite ...]

For every check setting stored (the probe frame and the fit's control: `carry@27`, `carry@30 +tcp`,
`carry@27-30 +tcp`, ...), across the policies checked on a cue-broken scene whose base also ran, paired
on seeds, on that scene and on its training twin:

- cue weight vs **cue cost** (points the base policy loses when the cue is placed at random: training
  minus broken, paired): if the check's cue weight measures cue use, policies with a larger weight lose
  more, and Spearman's rho is positive;
- W1(p, p_masked) vs **|PCD effect|** (the absolute paired difference of PCD alpha 1, GT masks, against
  the base on the checked scene): W1 near 0 says PCD cannot change the policy's action, so it should
  predict a small closed-loop effect.

Spearman's rho (scipy) with its two-sided p and the number of (policy, task, scene) points; with 10-20
points, |rho| under about 0.5 is not distinguishable from 0.
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
MIN_PAIRS = 50


def outcomes(stores: list[str]):
    """(cue costs by (task, policy, broken scene), PCD alpha-1 effects by (task, policy, scene), checks)."""
    from orchestrator.report.cells import cue_cost
    from orchestrator.report.stats import paired_difference
    from orchestrator.spec import decoder_knobs
    from orchestrator.store import ResultStore

    costs, effects, checks = {}, {}, []
    for path in stores:
        store = ResultStore(path, readonly=True)
        try:
            results = store.results()
            checks += store.diagnostics("object_reliance")
        finally:
            store.close()
        for c in cue_cost(results):
            if c["pairs"] >= MIN_PAIRS:
                costs[c["task"], c["policy"], c["broken"]] = -c["diff"]  # points lost when the cue breaks
        base = {s.pairing: bool(r["success_any"]) for s, r in results if s.method == "base"}
        pairs = defaultdict(list)
        for s, r in results:
            if (s.method == "pcd" and s.alpha == 1.0 and s.annotator == "gt" and s.beta == 0
                    and s.strategy == "all" and decoder_knobs(s) == "-"):
                b = base.get(s.pairing)
                if b is not None:
                    pairs[s.task, s.policy, s.shift].append((b, bool(r["success_any"])))
        for key, p in pairs.items():
            if len(p) >= MIN_PAIRS:
                effects[key] = abs(paired_difference(p).diff)
    return costs, effects, checks


def correlate(points: list[tuple[float, float]]) -> str:
    from scipy.stats import spearmanr

    if len(points) < 4:
        return f"- ({len(points)} points)"
    rho, p = spearmanr([a for a, _ in points], [b for _, b in points])
    return f"{rho:+.2f} (p {p:.2g}, n {len(points)})"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("stores", nargs="*", default=[str(ROOT / "experiments" / "cue_attempts" / "results.sqlite")])
    args = ap.parse_args()
    from orchestrator.report.reliance_tables import probe_label

    costs, effects, checks = outcomes(args.stores)
    by_setting: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for r in checks:
        key, setting = (r["task"], r["policy"], r["shift"]), probe_label(r)
        cue = r["fits"]["original"].get("cue")
        if cue is not None and key in costs:
            by_setting[setting]["cue"].append((cue["w"], costs[key]))
        if key in effects:
            by_setting[setting]["w1"].append((r["divergence_w1"]["mean"], effects[key]))
    print(f"{len(costs)} (policy, task, scene) cue costs and {len(effects)} PCD alpha-1 effects at >= {MIN_PAIRS} "
          f"pairs; {len(checks)} stored checks\n")
    print("| check setting | cue weight vs cue cost: Spearman rho | W1(p, p_masked) vs abs(PCD effect): Spearman rho |")
    print("| --- | --- | --- |")
    for setting in sorted(by_setting):
        print(f"| {setting} | {correlate(by_setting[setting]['cue'])} | {correlate(by_setting[setting]['w1'])} |")


if __name__ == "__main__":
    main()
