"""The SIMPLER Bridge study's tables (configs/studies/bridge.yaml), compactly, from its store:

1. each family's base success per task on the training scenes and on each Bridge shift (any-step success,
   Wilson 95% interval, seeds finished);
2. PCD with GT masks (alpha 0.2, 1) and the placebo mask against the base on the training scenes, paired on
   the seeds both finished: paired difference with Newcombe's 95% interval, pairs lost / won, exact McNemar
   p, Holm over the study's PCD cells; final-step difference beside it;
3. each shifted scene's base against the training scenes' base, paired on seeds the same way (Holm over the
   shift cells, a family of its own).

Seed k is SIMPLER's episode k mod 24 (docs/bridge.md), so the seeds of one cell repeat its 24 placements.
The "placements" column is the repeat-proof check: per placement, the arm's success rate over its seeds
against the base's, and an exact sign test over the placements where they differ (won / lost placements).

The summary (``bridge_summary.md``) has one row per task and policy instead (base; per arm the difference, Holm
p, sign test; then per shift the base's success and its difference from the training scenes). A partial run
reports what it has: the sweep is episode-major, so every cell grows together. The sweep's trials are those of
its config as it is now (the store's sweep membership), so a store also holding trials of an earlier checkpoint
under the same policy name keeps them as a record, out of these tables.
"""

from __future__ import annotations

import dataclasses
from collections import defaultdict
from pathlib import Path

import yaml
from scipy.stats import binomtest

from orchestrator.config import is_remote
from orchestrator.grid import weights_sha
from orchestrator.methods import is_baseline, method_of
from orchestrator.report.cells import fallback_rate
from orchestrator.report.stats import holm, mcnemar_p, paired_difference, wilson
from orchestrator.store import ResultStore
from orchestrator.studies import STUDIES
from workers.runtime import PROJECT_ROOT

EPISODES = 24  # SIMPLER's placements per Bridge task (workers.simulators.tasks.simpler.simpler_episode)


def _pts(d) -> str:
    return f"{100 * d.diff:+.1f} [{100 * d.low:+.1f}, {100 * d.high:+.1f}]"


def _rate(got: list[bool]) -> str:
    if not got:
        return "-"
    w = wilson(sum(got), len(got))
    return f"{100 * w.rate:.0f}% [{100 * w.low:.0f}, {100 * w.high:.0f}] ({len(got)})"


def base_table(results) -> list[str]:
    cells: dict = defaultdict(list)
    for s, r in results:
        if is_baseline(s):
            cells[(s.task, s.policy, s.shift)].append(bool(r["success_any"]))
    shifts = sorted({k[2] for k in cells}, key=lambda x: (x != "train", x))
    rows = [f"| task | policy | {' | '.join(shifts)} |", "| --- | --- |" + " --- |" * len(shifts)]
    for task, policy in sorted({k[:2] for k in cells}):
        out = [_rate(cells.get((task, policy, shift), [])) for shift in shifts]
        rows.append(f"| {task} | {policy} | {' | '.join(out)} |")
    return rows


def placement_sign_test(pairs: list[tuple[int, bool, bool]]) -> tuple[int, int, float]:
    """(placements where the arm's rate is above the base's, below it, exact two-sided sign-test p)."""
    per: dict = defaultdict(lambda: [0, 0, 0])
    for seed, b, a in pairs:
        cell = per[seed % EPISODES]
        cell[0] += b
        cell[1] += a
        cell[2] += 1
    won = sum(a > b for b, a, _ in per.values())
    lost = sum(a < b for b, a, _ in per.values())
    return won, lost, (binomtest(won, won + lost).pvalue if won + lost else 1.0)


def pcd_cells(results, arm) -> list[dict]:
    """One dict per (task, policy, arm) PCD cell, paired with the base on the seeds both finished: the paired
    any-step and final-step differences, McNemar p, Holm p over every cell given, the placement sign test."""
    return paired_cells(results, lambda s: arm(s) if method_of(s).contrasts else None)


def shift_cells(results) -> list[dict]:
    """pcd_cells' comparison for the scenes: each shifted scene's base against the training scenes' base."""
    return paired_cells(results, lambda s: s.shift if is_baseline(s) and s.shift != "train" else None)


def paired_cells(results, label) -> list[dict]:
    """Every trial that ``label`` names (``label(spec)``: the cell's name, or None for a trial outside the
    comparison) paired with the training scenes' base of its task, policy and seed; one dict per cell."""
    base = {(s.task, s.policy, s.seed): r for s, r in results if is_baseline(s) and s.shift == "train"}
    cells: dict = defaultdict(list)
    for s, r in results:
        b, name = base.get((s.task, s.policy, s.seed)), label(s)
        if name is not None and b is not None:
            cells[(s.task, s.policy, name)].append((s.seed, b, r))
    keys = sorted(cells)
    any_pairs = {k: [(bool(b["success_any"]), bool(r["success_any"])) for _, b, r in cells[k]] for k in keys}
    ps = [mcnemar_p(any_pairs[k]) for k in keys]
    out = []
    for k, p, p_holm in zip(keys, ps, holm(ps), strict=True):
        pairs = any_pairs[k]
        d = paired_difference(pairs)
        won, lost, sign_p = placement_sign_test([(seed, x, y) for (seed, _, _), (x, y) in zip(cells[k], pairs,
                                                                                            strict=True)])
        out.append(dict(task=k[0], policy=k[1], arm=k[2], diff=d, p=p, holm=p_holm, won=won, lost=lost,
                        sign_p=sign_p, rate=sum(y for _, y in pairs) / d.n, base_rate=sum(x for x, _ in pairs) / d.n,
                        fallback=fallback_rate([r for _, _, r in cells[k]]),
                        final=paired_difference([(bool(b["success_final"]), bool(r["success_final"]))
                                                 for _, b, r in cells[k]])))
    return out


def paired_table(cells: list[dict], what: str = "arm", base: str = "base") -> list[str]:
    rows = [f"| task | policy | {what} | pairs | success any-step ({what} vs {base}) | paired diff, points [95% CI] | "
            "lost / won | McNemar p | Holm p | placements won / lost (sign p) | final-step diff |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for c in cells:
        d = c["diff"]
        rows.append(f"| {c['task']} | {c['policy']} | {c['arm']} | {d.n} | {100 * c['rate']:.0f}% vs "
                    f"{100 * c['base_rate']:.0f}% | {_pts(d)} | {d.b} / {d.c} | {c['p']:.2g} | {c['holm']:.2g} "
                    f"| {c['won']} / {c['lost']} ({c['sign_p']:.2g}) | {_pts(c['final'])} |")
    return rows


def summary_table(results, arm) -> list[str]:
    """One row per task and policy: the base on the training scenes, then each arm's paired difference with its
    Holm p (over every PCD cell of the table), the placement sign test, and the share of its steps a
    default-preset safeguard decided (pcd_fallback): the closing note's table."""
    return _summary(results, pcd_cells(results, arm), "base (seeds)",
                    lambda c: f"{_pts(c['diff'])}; Holm p {c['holm']:.2g}; placements {c['won']} / {c['lost']} "
                              f"({c['sign_p']:.2g}); {c['diff'].n} pairs; safeguards {_fallback(c['fallback'])}")


def _fallback(rate: float | None) -> str:
    """The share of a PCD cell's steps whose pick a default-preset safeguard decided (pcd_fallback)."""
    return "-" if rate is None else f"{100 * rate:.1f}%"


def shift_summary_table(results) -> list[str]:
    """One row per task and policy: the training scenes' base, then per shift its base success and its paired
    difference from the training scenes (Holm over the shift cells)."""
    return _summary(results, shift_cells(results), "train (seeds)",
                    lambda c: f"{100 * c['rate']:.0f}%: {_pts(c['diff'])}; Holm p {c['holm']:.2g}; {c['diff'].n} pairs")


def _summary(results, cells: list[dict], first: str, text) -> list[str]:
    """The training scenes' base per task and policy, then one column per cell name (``text(cell)`` in it)."""
    by_key = {(c["task"], c["policy"], c["arm"]): c for c in cells}
    names = sorted({c["arm"] for c in cells})
    base: dict = defaultdict(list)
    for s, r in results:
        if is_baseline(s) and s.shift == "train":
            base[(s.task, s.policy)].append(bool(r["success_any"]))
    rows = [f"| task | policy | {first} | {' | '.join(names)} |", "| --- | --- | --- |" + " --- |" * len(names)]
    for task, policy in sorted(base, key=lambda k: (k[1], k[0])):
        out = [_rate(base[(task, policy)])]
        for name in names:
            c = by_key.get((task, policy, name))
            out.append(text(c) if c else "-")
        rows.append(f"| {task} | {policy} | {' | '.join(out)} |")
    return rows


def by_checkpoint(results, config: str, every: bool) -> list:
    """The trials of the config's current checkpoints, or (``every``) all of them with each policy named
    ``policy @hash``, so no cell mixes two checkpoints' trials."""
    if every:
        return [(dataclasses.replace(s, policy=f"{s.policy} {s.weights_tag}"), r) for s, r in results]
    policies = yaml.safe_load(Path(config).read_text())["policies"]
    current = {name: weights_sha(path if is_remote(path) else str(PROJECT_ROOT / path))
               for name, path in policies.items()}
    return [(s, r) for s, r in results if current.get(s.policy) == s.policy_sha]


def tables(store_path: str | Path) -> dict[str, str]:
    """``bridge_tables.md`` (base per scene, PCD and the placebo against the base, each shift against the
    training scenes) and ``bridge_summary.md``, for every sweep of the bridge study kind in the store."""
    store = ResultStore(store_path, readonly=True)
    try:
        sweeps = [s["name"] for s in store.sweeps() if s["study"] == "bridge"]
        results = [x for name in sweeps for x in store.results(name)]
    finally:
        store.close()
    return render(results)


def render(results) -> dict[str, str]:
    """The two tables' text from (spec, result) pairs. Trials of another episode cap or chunk execution (the
    optional scene axes) never pool or pair: each such group gets its own tables, headed by what it ran."""
    groups: dict[tuple, list] = {}
    for s, r in results:
        groups.setdefault((s.max_steps or 0, s.chunk_execution or 1), []).append((s, r))
    parts = [_render_group(group, *key) for key, group in sorted(groups.items())] or [_render_group([], 0, 1)]
    return {name: "\n".join(part[name] for part in parts) for name in ("bridge_tables.md", "bridge_summary.md")}


def _render_group(results, cap: int, chunk: int) -> dict[str, str]:
    arm = STUDIES.get("bridge").x_of
    full = ["Base success (any-step, Wilson 95%, seeds):\n", "\n".join(base_table(results)),
            "\nPCD and the placebo against the base, training scenes, paired on seeds:\n",
            "\n".join(paired_table(pcd_cells(results, arm))),
            "\nEach shifted scene's base against the training scenes' base, paired on seeds (Holm over these "
            "cells):\n", "\n".join(paired_table(shift_cells(results), what="scene", base="train"))]
    summary = ["\n".join(summary_table(results, arm)),
               "\nThe shifted scenes' base against the training scenes' (success; paired difference, points):\n",
               "\n".join(shift_summary_table(results))]
    notes = []
    if cap:  # a smoke run's short episodes (the config's max_steps)
        notes.append(f"Episodes capped at {cap} steps (the config's max_steps), not the tasks' horizons.\n")
    if chunk > 1:
        notes.append(f"Each decided chunk runs {chunk} steps open loop (chunk_execution).\n")
    full, summary = [*notes, *full], [*notes, *summary]
    return {"bridge_tables.md": "\n".join(full) + "\n", "bridge_summary.md": "\n".join(summary) + "\n"}
