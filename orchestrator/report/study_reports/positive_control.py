"""The positive control's tables: per cell, the committed prediction beside what the study measured, the paired
difference to the base with its 95% interval and the McNemar p (raw and Holm); and the short form, one row per
task, decoder and pi_c (the base, PCD at alpha 0.2 and 1 with every task object masked, and the placebo,
predicted -> measured). The numbers are the cell rows' (orchestrator.report.cells), printed compactly."""

from __future__ import annotations

from pathlib import Path

from orchestrator.methods import method
from orchestrator.report.data import report_data

DECODER = {"control_token": "token", "control_sample": "KDE-PM"}


def tables(store_path: str | Path) -> dict[str, str]:
    """Per positive-control sweep in the store (one: ``positive_control_tables.md``; several: each named after
    its sweep, ``positive_control_<sweep>_tables.md``), the full table and the summary."""
    studies = [d for d in report_data(store_path) if d["study"] == "positive_control"]
    out = {}
    for data in studies:
        stem = "positive_control" if len(studies) == 1 else f"positive_control_{data['name']}"
        head = f"{data['episodes']} episodes, {data['counts']}\n"
        out[f"{stem}_tables.md"] = "\n".join([head, *full(data["rows"])]) + "\n"
        out[f"{stem}_summary.md"] = "\n".join([head, *summary(data["rows"])]) + "\n"
    return out


def full(rows: list[dict]) -> list[str]:
    out = ["| task | π_c | decoder | arm | predicted | measured (any step) | paired diff, points [95% CI] (lost/won) "
           "| McNemar p | Holm p |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in sorted(rows, key=lambda r: (r["task"], r["family"], r["policy"], not method(r["method"]).baseline)):
        a, d = r["any_step"], r["diff_any"]
        pi = r["policy"].rsplit("_pc", 1)[-1]
        diff = "-" if d is None else (f"{100 * d['diff']:+.0f} [{100 * d['low']:+.0f}, {100 * d['high']:+.0f}] "
                                      f"({d['b']}/{d['c']})")
        out.append(f"| {r['task']} | {int(pi) / 100:g} | {DECODER.get(r['family'], r['family'])} | {r['x']} | "
                   + ("-" if r["predicted"] is None else f"{100 * r['predicted']:.0f}%")
                   + f" | {100 * a['rate']:.0f}% ({a['k']}/{a['n']}) | {diff} | "
                   + ("-" if r["p_any"] is None else f"{r['p_any']:.2g}") + " | "
                   + ("-" if r["p_holm_any"] is None else f"{r['p_holm_any']:.2g}") + " |")
    return out


def _cell(r: dict | None, diff: bool = True) -> str:
    if r is None:
        return "-"
    pred = "" if r["predicted"] is None else f"{100 * r['predicted']:.0f} -> "
    text = f"{pred}{100 * r['any_step']['rate']:.0f}%"
    d = r["diff_any"]
    if diff and d is not None:
        text += f" ({100 * d['diff']:+.0f} [{100 * d['low']:+.0f}, {100 * d['high']:+.0f}]"
        text += f", Holm p {r['p_holm_any']:.2g})" if r["p_holm_any"] < 0.05 else ")"
    return text


def summary(rows: list[dict]) -> list[str]:
    by = {(r["task"], r["family"], r["policy"], r["x"]): r for r in rows}
    out = ["| task | decoder | π_c | base: predicted -> measured | PCD α=0.2 | PCD α=1 | placebo α=1 |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    for task, family, policy in sorted({k[:3] for k in by}):
        pi = int(policy.rsplit("_pc", 1)[-1]) / 100
        cells = [by.get((task, family, policy, x)) for x in ("base", "PCD α=0.2 all", "PCD α=1 all",
                                                              "PCD α=1 all placebo")]
        out.append(f"| {task} | {DECODER.get(family, family)} | {pi:g} | {_cell(cells[0], diff=False)} | "
                   + " | ".join(_cell(c) for c in cells[1:]) + " |")
    return out
