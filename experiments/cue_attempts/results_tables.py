"""Print a study's cells from a results store as the compact tables of RESULTS.md.

    python experiments/cue_attempts/results_tables.py experiments/cue_attempts/results.sqlite results_visual_shifts
    python experiments/cue_attempts/results_tables.py experiments/cue_attempts/results.sqlite results_main \
        --policy ar_multitask --task move_near
    python experiments/cue_attempts/results_tables.py experiments/cue_attempts/results.sqlite results_main \
        results_main_pick_cube --matrix
    python experiments/cue_attempts/results_tables.py experiments/cue_attempts/results.sqlite 'results_*' --count

Every figure comes from `pcd report`'s own cell rows (orchestrator/report/): Wilson 95% intervals,
gain relative to the base cell, exact McNemar p on the shared seeds. This only picks and formats them.
"""

from __future__ import annotations

import argparse
import fnmatch
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from orchestrator.report.data import report_data  # noqa: E402

HEADER = ("| task | scene | policy | method | success any-step [95% CI] | final-step | gain | McNemar p | pairs |\n"
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- |")


def method_label(row: dict) -> str:
    if row["method"] == "base":
        return "base"
    beta = f" β={row['beta']:g}" if row["beta"] else ""
    return f"PCD α={row['alpha']:g} {row['annotator']}{beta}"


def pct(r: dict) -> str:
    return f"{100 * r['rate']:.0f}% [{100 * r['low']:.0f}, {100 * r['high']:.0f}] ({r['k']}/{r['n']})"


def p_value(row: dict) -> str:
    return "-" if row["p_any"] is None else f"{row['p_any']:.2g}"


def line(row: dict) -> str:
    gain = "-" if row["gain_any"] is None else f"{100 * row['gain_any']:+.0f}%"
    p = p_value(row)
    pairs = row["any_step"]["n"] if row["method"] == "base" else row["pairs"]
    return (f"| {row['task']} | {row['shift']} | {row['policy']} | {method_label(row)} | {pct(row['any_step'])} | "
            f"{pct(row['final_step'])} | {gain} | {p} | {pairs} |")


MATRIX_COLUMNS = ("gt", "point", "box", "color_detector")


def matrix(rows: list[dict]) -> str:
    """One line per (task, scene, policy): the base, then PCD at α = 1 (β = 0) per annotation, as
    success any-step with the McNemar p against the base; '·' where the cell was not run; pairs: the
    fewest paired episodes among the line's cells."""
    out = ["| task | scene | policy | base | " + " | ".join(f"PCD {a}" for a in MATRIX_COLUMNS) + " | pairs |",
           "| --- | --- | --- | --- |" + " --- |" * (len(MATRIX_COLUMNS) + 1)]
    keys = sorted({(r["task"], r["shift"], r["policy"]) for r in rows})
    for key in keys:
        cells = {("base" if r["method"] == "base" else r["annotator"]): r for r in rows
                 if (r["task"], r["shift"], r["policy"]) == key
                 and (r["method"] == "base" or (r["method"] == "pcd" and r["alpha"] == 1 and not r["beta"]))}
        if "base" not in cells:
            continue
        text = [f"{100 * cells['base']['any_step']['rate']:.0f}%"]
        for a in MATRIX_COLUMNS:
            r = cells.get(a)
            text.append("·" if r is None else f"{100 * r['any_step']['rate']:.0f}% (p {p_value(r)})")
        pairs = min([cells["base"]["any_step"]["n"]] + [r["pairs"] for a, r in cells.items() if a != "base"])
        out.append(f"| {' | '.join(key)} | " + " | ".join(text) + f" | {pairs} |")
    return "\n".join(out)


CELL_KEY = ("task", "shift", "policy", "method", "alpha", "annotator", "tracker", "inpainter", "beta", "strategy",
            "cfg_weight", "cfg_start")


def count(rows: list[dict], min_pairs: int) -> str:
    """Distinct PCD cells (α > 0) with at least ``min_pairs`` paired episodes, a cell run by several
    studies counted once, and how many differ from their base at p < 0.05 (exact McNemar), by sign."""
    cells = {tuple(r[k] for k in CELL_KEY): r for r in rows
             if r["method"] != "base" and r["alpha"] and (r["pairs"] or 0) >= min_pairs}
    significant = [r for r in cells.values() if r["p_any"] is not None and r["p_any"] < 0.05]
    above = sum(r["gain_any"] > 0 for r in significant)
    return (f"{len(cells)} distinct PCD cells at >= {min_pairs} pairs: {above} significantly above their base, "
            f"{len(significant) - above} below (p < 0.05)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store")
    ap.add_argument("sweeps", nargs="+", metavar="sweep",
                    help="sweep names or shell patterns such as 'results_*' (pcd status STORE lists them)")
    for field in ("task", "shift", "policy", "method"):
        ap.add_argument(f"--{field}", help=f"only cells with this {field}")
    ap.add_argument("--matrix", action="store_true",
                    help="one line per (task, scene, policy): base and PCD α=1 per annotation")
    ap.add_argument("--count", action="store_true",
                    help="count the distinct PCD cells and those significantly above / below their base")
    ap.add_argument("--min-pairs", type=int, default=100, help="--count: the fewest paired episodes a cell needs")
    args = ap.parse_args(argv)
    studies = {d["name"]: d for d in report_data(args.store)}
    names = [n for pattern in args.sweeps for n in (fnmatch.filter(studies, pattern) or [pattern])]
    missing = [s for s in names if s not in studies]
    if missing:
        ap.error(f"no sweep {missing[0]!r} in {args.store} (it has: {', '.join(studies)})")
    picked = [studies[s] for s in dict.fromkeys(names)]
    rows = [r for data in picked for r in data["rows"]
            if all(getattr(args, f) in (None, r[f]) for f in ("task", "shift", "policy", "method"))]
    episodes, hours = sum(d["episodes"] for d in picked), sum(d["episode_hours"] for d in picked)
    if args.count:
        print(count(rows, args.min_pairs))
        return 0
    if args.matrix:
        print(matrix(rows))
        print(f"\n{episodes} episodes in the studies, {hours:.2f} h of worker time.")
        return 0
    order = {"base": 0, "pcd": 1}
    annotators = {None: 0, "gt": 1, "point": 2, "box": 3}  # then detectors, by name
    rows.sort(key=lambda r: (r["task"], r["shift"], r["policy"], order.get(r["method"], 2),
                             annotators.get(r["annotator"], 4), r["annotator"] or "", r["alpha"], r["beta"]))
    print(HEADER)
    print("\n".join(line(r) for r in rows))
    print(f"\n{episodes} episodes in the stud{'y' if len(picked) == 1 else 'ies'}, {hours:.2f} h of worker time.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
