"""The pre-registered test's table (configs/preregistered/README.md): per policy, each arm against the base on
the cue-broken scenes (paired on the seeds both finished: success, paired difference with Newcombe's 95%
interval, exact McNemar p, Holm over the three PCD arms), the cue cost (base on the training scenes vs the
cue-broken ones), and every arm pooled over the policies. Any-step success decides; final-step is beside it.

A partial run reports what it has, with its pair counts: the sweep is episode-major, so every arm grows
together. The roles and seed counts are the pre-registration's.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

from orchestrator.methods import is_baseline
from orchestrator.report.cells import cue_cost
from orchestrator.report.stats import holm, mcnemar_p, paired_difference
from orchestrator.store import ResultStore
from orchestrator.studies import STUDIES

ROLE = {"preregistered_primary": "primary (attempt 13)", "preregistered_attempt19": "secondary (attempt 19)",
        "preregistered_attempt10": "secondary (attempt 10)"}
SEEDS = {"preregistered_primary": 800, "preregistered_attempt19": 300, "preregistered_attempt10": 300}


def _pts(d: dict) -> str:
    return f"{100 * d['diff']:+.1f} [{100 * d['low']:+.1f}, {100 * d['high']:+.1f}]"


def _arm_pairs(results) -> dict[str, dict[str, list[tuple[bool, bool]]]]:
    """arm label -> metric -> (base, arm) outcomes on the cue-broken scenes, paired by seed."""
    arm = STUDIES.get("preregistered").x_of
    base = {s.pairing: r for s, r in results if is_baseline(s)}
    out: dict = defaultdict(lambda: defaultdict(list))
    for s, r in results:
        b = base.get(s.pairing)
        if not is_baseline(s) and b is not None:
            for metric in ("success_any", "success_final"):
                out[arm(s)][metric].append((bool(b[metric]), bool(r[metric])))
    return out


def tables(store_path: str | Path) -> dict[str, str]:
    store = ResultStore(store_path, readonly=True)
    try:
        return {"preregistered_tables.md": "\n".join(_lines(store)) + "\n"}
    finally:
        store.close()


def _lines(store: ResultStore) -> list[str]:
    sweeps = [s["name"] for s in store.sweeps() if s["name"] in ROLE]
    pooled: dict = defaultdict(lambda: defaultdict(list))
    out = ["| policy | arm | pairs | success any-step (arm vs base) | paired diff, points [95% CI] | lost / won "
           "| McNemar p | Holm p | final-step diff |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    costs = []
    for name in sweeps:
        results = store.results(name)
        arms = _arm_pairs(results)
        labels = sorted(arms)
        ps = [mcnemar_p(arms[a]["success_any"]) for a in labels]
        for label, p, p_holm in zip(labels, ps, holm(ps), strict=True):
            pairs = arms[label]["success_any"]
            d, f = paired_difference(pairs), paired_difference(arms[label]["success_final"])
            rate = sum(y for _, y in pairs) / d.n
            base_rate = sum(x for x, _ in pairs) / d.n
            out.append(f"| {ROLE[name]} | {label} | {d.n} of {SEEDS[name]} | {100 * rate:.1f}% vs "
                       f"{100 * base_rate:.1f}% | {_pts(vars(d))} | {d.b} / {d.c} | {p:.2g} | {p_holm:.2g} "
                       f"| {_pts(vars(f))} |")
            for metric in ("success_any", "success_final"):
                pooled[label][metric] += arms[label][metric]
        costs += [(name, c) for c in cue_cost(results)]
    for label in sorted(pooled):
        d = paired_difference(pooled[label]["success_any"])
        f = paired_difference(pooled[label]["success_final"])
        out.append(f"| pooled over the {len(sweeps)} policies | {label} | {d.n} | - | {_pts(vars(d))} | {d.b} / {d.c} "
                   f"| {mcnemar_p(pooled[label]['success_any']):.2g} | - | {_pts(vars(f))} |")
    out += ["\nThe cue cost, re-measured on the test's seeds (base policy, training scenes vs cue-broken ones):\n",
            "| policy | scenes | pairs | success: training -> broken | paired diff, points [95% CI] "
            "| won training / broken only | McNemar p |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for name, c in costs:
        out.append(f"| {ROLE[name]} | {c['scene']} -> {c['broken']} | {c['pairs']} | {100 * c['train_rate']:.1f}% -> "
                   f"{100 * c['broken_rate']:.1f}% | {_pts(c)} | {c['b']} / {c['c']} | {c['p']:.2g} |")
    return out
