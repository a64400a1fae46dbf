"""The writers: the console table `pcd sweep` prints, and `pcd report`'s Markdown, LaTeX and CSV, all from
the cell rows of ``orchestrator.report.cells.summarise``; the cue-cost and pooled-by-alpha tables."""

from __future__ import annotations

import csv
import io

from tabulate import tabulate

from orchestrator.methods import method
from orchestrator.report.cells import BUDGET, CELL_FIELDS, SCENE_EXTRAS, label, scene
from orchestrator.studies import STUDIES


def format_budget(budget: dict[str, float] | None) -> str:
    return "-" if budget is None else " / ".join(f"{budget[k]:.1f}" for k in BUDGET)


def _knob(row: dict) -> str:
    return method(row["method"]).knob_column(row)


CONSOLE_HEADERS = ["task", "shift", "policy", "method", "alpha / cfg", "annotator", "tracker", "inpaint", "beta",
                   "strategy", "decoder", "success any-step (95% Wilson CI)", "success final-step (95% CI)",
                   "mask fail", "PCD fallback", "policy ms", "step ms",
                   "ms: render / physics / policy / mask / transport / queue"]


def format_table(rows: list[dict]) -> str:
    """The table `pcd sweep` prints when it ends: one line per cell."""

    def rate(r: dict) -> str:
        return f"{100 * r['rate']:5.1f}% [{100 * r['low']:4.1f}, {100 * r['high']:5.1f}] ({r['k']}/{r['n']})"

    table = [[r["task"], scene(r), r["policy_label"], r["method"], _knob(r), r["annotator"] or "-",
              r["tracker"] or "-", r["inpainter"] or "-", "-" if method(r["method"]).baseline else f"{r['beta']:g}",
              r["strategy"] or "-", r["decoder"], rate(r["any_step"]), rate(r["final_step"]),
              f"{100 * r['mask_failure_rate']:.1f}%",
              "-" if r["pcd_fallback"] is None else f"{100 * r['pcd_fallback']:.1f}%",
              f"{r['policy_ms']:.1f}", f"{r['step_ms']:.1f}", format_budget(r["budget_ms"])] for r in rows]
    return tabulate(table, headers=CONSOLE_HEADERS, tablefmt="github")


CUE_COST_HEADERS = ["task", "policy", "training scene", "cue broken", "pairs", "success: training -> broken",
                    "paired diff, points [95% CI]", "won training / broken only", "McNemar p"]


def cue_cost_rows(rows: list[dict]) -> list[list[str]]:
    return [[r["task"], r["policy"], r["scene"], r["broken"], str(r["pairs"]),
             f"{100 * r['train_rate']:.1f}% -> {100 * r['broken_rate']:.1f}%",
             f"{100 * r['diff']:+.1f} [{100 * r['low']:+.1f}, {100 * r['high']:+.1f}]", f"{r['b']} / {r['c']}",
             f"{r['p']:.2g}"] for r in rows]


POOLED_HEADERS = ["alpha", "cells", "pairs", "paired diff, points [95% CI]", "lost / won", "McNemar p"]


def pooled_table_rows(rows: list[dict]) -> list[list[str]]:
    return [[f"{r['alpha']:g}", str(r["cells"]), str(r["pairs"]),
             f"{100 * r['diff']:+.1f} [{100 * r['low']:+.1f}, {100 * r['high']:+.1f}]", f"{r['b']} / {r['c']}",
             f"{r['p']:.2g}"] for r in rows]


def pooled_markdown(rows: list[dict]) -> str:

    return ("### Every paired PCD cell, pooled by alpha (GT masks, beta = 0)\n\n"
            + tabulate(pooled_table_rows(rows), POOLED_HEADERS, tablefmt="github")
            + "\n\nEach PCD episode paired with the base episode of its task, scene, policy and seed; cells share "
              "policies and seeds, so this summarises the store rather than testing one cell.\n")


# -- tables ----------------------------------------------------------------------------------------
HEADERS = ["task", "scene", "policy", "method", "x", "setting", "predicted", "success any-step [95% CI]",
           "success final-step [95% CI]", "gain any-step", "paired diff any-step [95% CI]", "McNemar p (any)",
           "Holm p (any)", "pairs", "mask fail", "PCD fallback", "policy ms", "step ms",
           "ms: render / physics / policy / mask / transport / queue", "saliency in objects"]


def _pct(r: dict) -> str:
    if r["n"] == 0:
        return "-"
    return f"{100 * r['rate']:.1f}% [{100 * r['low']:.1f}, {100 * r['high']:.1f}] ({r['k']}/{r['n']})"


def _diff(d: dict | None) -> str:
    if d is None:
        return "-"
    return f"{100 * d['diff']:+.1f} [{100 * d['low']:+.1f}, {100 * d['high']:+.1f}] ({d['b']}-/{d['c']}+)"


def _p(p: float | None) -> str:
    return "-" if p is None else f"{p:.3g}"


def table_rows(data: dict) -> list[list[str]]:
    out = []
    for r in data["rows"]:
        gain = "-" if r["gain_any"] is None else f"{100 * r['gain_any']:+.0f}%"
        predicted = "-" if r.get("predicted") is None else f"{100 * r['predicted']:.0f}%"
        out.append([r["task"], scene(r), r["policy"], r["method"], label(r["x"]), r["setting"], predicted,
                    _pct(r["any_step"]), _pct(r["final_step"]), gain, _diff(r.get("diff_any")), _p(r["p_any"]),
                    _p(r.get("p_holm_any")), str(r["pairs"]), f"{100 * r['mask_failure_rate']:.1f}%",
                    "-" if r["pcd_fallback"] is None else f"{100 * r['pcd_fallback']:.1f}%",
                    f"{r['policy_ms']:.1f}", f"{r['step_ms']:.1f}", format_budget(r["budget_ms"]),
                    "-" if r["saliency_in_objects"] is None else
                    f"{100 * r['saliency_in_objects']:.1f}% (n={r['saliency_episodes']})"])
    return out


def repeats_column(x: str | None) -> bool:
    """Whether a study's x is one of the table's fixed columns (task, scene, policy, method), so that
    its own column would only repeat it."""
    return x in ("task", "shift", "policy", "method")


def _table(data: dict) -> tuple[list[str], list[list[str]]]:
    """Headers and rows; the study's own column is left out when it only repeats a fixed one (a shift
    study's x is the scene, with the setting column's text appended)."""
    x = STUDIES.get(data["study"]).x if data["study"] in STUDIES.names() else None
    keep = [i for i, h in enumerate(HEADERS) if not (h == "x" and repeats_column(x))
            and not (h == "predicted" and not data.get("predicted"))]
    headers = [HEADERS[i] if HEADERS[i] != "x" else data["x_label"] for i in keep]
    return headers, [[row[i] for i in keep] for row in table_rows(data)]


def markdown(data: dict) -> str:

    headers, rows = _table(data)
    return (f"### {data['title']} (`{data['name']}`)\n\n" + tabulate(rows, headers, tablefmt="github")
            + "\n\nSuccess: share of episodes (any step / final step), Wilson 95% intervals; gain: relative to the "
              "base cell (same task, scene, policy); paired diff: method - base in points on the seeds they share, "
              "Newcombe's paired 95% interval, (b-/c+) the pairs the method lost / won; p: exact McNemar test on "
              "those seeds, and Holm-adjusted over the study's cells."
            + (" Predicted: the committed prediction (docs/positive_control_prediction.md)."
               if data.get("predicted") else "")
            + (f" {data['episodes']} episodes, {data['episode_hours']:.2f} h of simulator + policy time in the "
               "workers." if data.get("episodes") else "") + "\n"
            + ("\n**What breaking the cue costs the base policy** (the same seeds on the training scene and on its "
               "cue-broken twin):\n\n" + tabulate(cue_cost_rows(data["cue_cost"]), CUE_COST_HEADERS,
                                                     tablefmt="github") + "\n" if data.get("cue_cost") else "")
            + mechanism_markdown(data))


MECHANISM_HEADERS = ["task", "scene", "policy", "method", "x", "trials", "grasped", "first grasp (step)",
                     "held at end", "closest gripper-object (cm)", "final object-target (cm)",
                     "|PCD - base| translation: mean / p90", "|PCD - base| gripper: mean / p90", "safeguards (steps)"]


def _num(v: float | None, scale: float = 1.0, fmt: str = ".1f") -> str:
    return "-" if v is None else f"{scale * v:{fmt}}"


def mechanism_rows(rows: list[dict]) -> list[list[str]]:
    """One line per cell whose trials store the mechanism fields (cells.mechanism)."""
    out = []
    for r in rows:
        m = r.get("mechanism")
        if m is None:
            continue
        by = m["fallback_by"]
        safeguards = "-" if by is None else ", ".join(f"{k} {100 * v:.1f}%" for k, v in by.items()) or "none"
        out.append([r["task"], scene(r), r["policy"], r["method"], label(r["x"]), str(m["trials"]),
                    f"{100 * m['grasped']:.0f}%", _num(m["first_grasp_step"]), f"{100 * m['held_at_end']:.0f}%",
                    _num(m["closest_gripper_m"], 100), _num(m["final_target_m"], 100),
                    f"{_num(m['dev_translation_mean'], 1, '.4f')} / {_num(m['dev_translation_p90'], 1, '.4f')}",
                    f"{_num(m['dev_gripper_mean'], 1, '.3f')} / {_num(m['dev_gripper_p90'], 1, '.3f')}", safeguards])
    return out


def mechanism_markdown(data: dict) -> str:

    rows = mechanism_rows(data["rows"])
    if not rows:
        return ""
    return ("\n**What the episodes did with the task's objects** (the trials that store it): grasped: share of "
            "episodes that grasped the source object, first grasp: its mean step; held at end: still grasped after "
            "the last step; distances: means over the episodes (closest the gripper came to the source object, and "
            "the source object's distance to its target at the end); |PCD - base|: per episode the mean and 90th "
            "percentile over its steps of the executed action's distance from the same step's base action "
            "(translation dims' norm, and the gripper), averaged over episodes; safeguards: share of steps whose "
            "pick a decoder safeguard decided, by safeguard.\n\n"
            + tabulate(rows, MECHANISM_HEADERS, tablefmt="github") + "\n")


def latex(data: dict) -> str:
    def esc(s: str) -> str:
        for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#"),
                     ("$", r"\$"), ("{", r"\{"), ("}", r"\}"), ("~", r"\textasciitilde{}"), ("^", r"\^{}")):
            s = s.replace(a, b)
        return s

    headers, rows = _table(data)
    lines = [r"\begin{table}[t]", r"\centering", r"\small", r"\begin{tabular}{" + "l" * len(headers) + "}",
             r"\toprule", " & ".join(esc(h) for h in headers) + r" \\", r"\midrule"]
    lines += [" & ".join(esc(c) for c in row) + r" \\" for row in rows]
    lines += [r"\bottomrule", r"\end{tabular}", r"\caption{" + esc(data["title"]) + r". Wilson 95\% intervals; "
              r"p: exact McNemar vs base on shared seeds.}", r"\end{table}"]
    return "\n".join(lines) + "\n"


def csv_text(data: dict) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    cells = [*CELL_FIELDS, *(f for f in SCENE_EXTRAS if any(r.get(f) is not None for r in data["rows"]))]
    w.writerow([*cells, "x", "setting", "series", "any_k", "any_n", "any_rate", "any_low", "any_high", "final_k",
                "final_rate", "final_low", "final_high", "gain_any", "p_any", "gain_final", "p_final", "diff_any",
                "diff_any_low", "diff_any_high", "p_holm_any", "predicted", "pairs",
                "mask_failure_rate", "pcd_fallback", "policy_ms", "step_ms", "policy_rss_mb", "saliency_in_objects",
                *(f"{k}_ms" for k in BUDGET), "stand_ins"])
    for r in data["rows"]:
        a, f = r["any_step"], r["final_step"]
        w.writerow([*(r.get(k) for k in cells), r["x"], r["setting"], r["series"], a["k"], a["n"], a["rate"],
                    a["low"], a["high"], f["k"], f["rate"], f["low"], f["high"], r["gain_any"], r["p_any"],
                    r["gain_final"], r["p_final"], *_diff_cells(r.get("diff_any")), r.get("p_holm_any"),
                    r.get("predicted"), r["pairs"], r["mask_failure_rate"], r["pcd_fallback"],
                    r["policy_ms"], r["step_ms"], r["policy_rss_mb"], r["saliency_in_objects"],
                    *((r["budget_ms"] or {}).get(k) for k in BUDGET), r.get("stand_ins")])
    return buf.getvalue()


def _diff_cells(d: dict | None) -> list:
    return [None, None, None] if d is None else [d["diff"], d["low"], d["high"]]
