"""`pcd report STORE`: per study, a paper-style table (Markdown, LaTeX, CSV) and plots (PNG, SVG).

Every number is computed from the store's finished trials:
- success at any step and at the final step (always labelled), 95% Wilson intervals;
- relative gain over the base cell with the same task, scene and policy: (rate - base) / base;
- a paired comparison with that base on the shared seeds: the difference in success (method - base)
  with Newcombe's paired 95% interval, the exact McNemar p (a two-sided binomial test on the discordant
  pairs; p = 1 when there are none) and its Holm adjustment over the study's cells (many cells, one
  family of tests);
- where the study was run against a committed prediction (the positive control), the predicted success;
- the per-step mask-failure rate, decision latency (policy ms), whole-step ms and the policy
  replica's resident memory.

    python -m orchestrator.cli report runs/studies-smoke.sqlite --out runs/report [--html runs/site]
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections import defaultdict
from pathlib import Path

from orchestrator.aggregate import (
    BUDGET,
    decoder_knobs,
    fallback_rate,
    format_budget,
    holm,
    mcnemar_p,
    paired_difference,
    step_budget,
    wilson,
)
from orchestrator.spec import OPTIONAL
from orchestrator.store import ResultStore
from orchestrator.studies import STUDIES, Study, setting, study_kind, sweep_title

CELL_FIELDS = ("task", "shift", "policy", "family", "method", "alpha", "annotator", "tracker", "inpainter", "beta",
               "strategy", "cfg_weight", "cfg_start", "decoder_preset", *OPTIONAL)


def _rate(k: int, n: int) -> dict:
    r = wilson(k, n)
    return {"k": k, "n": n, "rate": r.rate, "low": r.low, "high": r.high}


def _mean_per_step(rows: list[dict], key: str) -> float:
    steps = sum(r["steps"] for r in rows)
    return sum(r["timings_ms"].get(key, 0.0) * r["steps"] for r in rows) / max(steps, 1)


def _label(value) -> str:
    return "-" if value is None else (f"{value:g}" if isinstance(value, float) else str(value))


def study_rows(results, study: Study, saliency: dict[str, float] | None = None,
               config: dict | None = None) -> list[dict]:
    """One dict per cell: its fields, the study's x and series, rates, gains, paired comparisons, costs,
    where `pcd saliency` ran the mean share of saliency inside the task objects (original frames), and
    where the study has one, the committed prediction (``config``: the sweep's, to find checkpoints)."""
    saliency = saliency or {}
    cells: dict[tuple, list] = defaultdict(list)
    for spec, res in results:
        cells[spec.cell].append((spec, res))
    base_by_seed: dict[tuple, dict[int, dict]] = defaultdict(dict)
    for spec, res in results:
        if spec.method == "base":
            base_by_seed[spec.task, spec.shift, spec.policy][spec.seed] = res
    rows = []
    for _, members in sorted(cells.items(), key=lambda kv: tuple(str(x) for x in kv[0])):
        spec = members[0][0]
        res = [r for _, r in members]
        n, steps = len(res), sum(r["steps"] for r in res)
        row = {f: getattr(spec, f) for f in CELL_FIELDS}
        keeps_x = callable(study.x) or study.x in ("shift", "method", "policy")  # axes base cells have too
        row["x"] = study.x_of(spec) if spec.method != "base" or keeps_x else "base"
        row["setting"] = setting(spec)
        row["decoder"] = decoder_knobs(spec)
        row["series"] = " / ".join(_label(getattr(spec, f)) for f in study.series)
        row["any_step"] = _rate(sum(r["success_any"] for r in res), n)
        row["final_step"] = _rate(sum(r["success_final"] for r in res), n)
        row["mask_failure_rate"] = sum(r["mask_failures"] for r in res) / max(steps, 1)
        row["pcd_fallback"] = fallback_rate(res)
        row["policy_ms"] = _mean_per_step(res, "policy_ms")
        row["step_ms"] = sum(_mean_per_step(res, k) for k in ("policy_ms", "mask_ms", "env_ms"))
        row["budget_ms"] = step_budget(res)
        row["policy_rss_mb"] = max((r.get("policy_rss_mb", 0.0) for r in res), default=0.0)
        sal = [saliency[s.trial_id] for s, _ in members if s.trial_id in saliency]
        row["saliency_in_objects"] = float(sum(sal) / len(sal)) if sal else None
        row["saliency_episodes"] = len(sal)
        base = base_by_seed.get((spec.task, spec.shift, spec.policy), {})
        pairs = [(base[s.seed], r) for s, r in members if s.seed in base]
        row["predicted"] = study.predict(spec, config or {}) if study.predict else None
        for key, metric in (("any", "success_any"), ("final", "success_final")):
            if spec.method == "base" or not base:
                row[f"gain_{key}"], row[f"p_{key}"], row[f"diff_{key}"] = None, None, None
                continue
            b_rate = sum(r[metric] for r in base.values()) / len(base)
            rate = row["any_step" if key == "any" else "final_step"]["rate"]
            row[f"gain_{key}"] = (rate - b_rate) / b_rate if b_rate > 0 else None
            outcomes = [(bool(b[metric]), bool(r[metric])) for b, r in pairs]
            row[f"p_{key}"] = mcnemar_p(outcomes)
            diff = paired_difference(outcomes)
            row[f"diff_{key}"] = None if diff is None else {"diff": diff.diff, "low": diff.low, "high": diff.high,
                                                            "b": diff.b, "c": diff.c}
        row["pairs"] = len(pairs)
        rows.append(row)
    for key in ("any", "final"):  # the study's cells are one family of tests
        for row, adjusted in zip(rows, holm([r[f"p_{key}"] for r in rows]), strict=True):
            row[f"p_holm_{key}"] = adjusted
    seen: dict[tuple, int] = defaultdict(int)
    for row in rows:
        seen[row["series"], str(row["x"])] += 1
    for row in rows:  # two cells at one x of one series (a knob the study does not vary): tell them apart
        if seen[row["series"], str(row["x"])] > 1:
            row["x"] = f"{row['x']} ({row['setting']})"
    return rows


def pooled_by_alpha(results) -> list[dict]:
    """Every PCD trial of the store paired with the base trial of its task, scene, policy and seed, pooled by
    alpha: the paired difference (Newcombe's paired 95% interval) and the exact McNemar p over all such
    pairs. The main setting only, GT annotation and beta = 0 (other annotations and beta are studies of their
    own); cells share policies and seeds, so the pairs are not independent across cells: a summary, not a
    test of one cell."""
    base = {(s.task, s.shift, s.policy, s.seed): r for s, r in results if s.method == "base"}
    pooled: dict[float, list] = defaultdict(list)
    cells: dict[float, set] = defaultdict(set)
    for spec, res in results:
        if spec.method != "pcd" or spec.annotator != "gt" or spec.beta != 0:
            continue
        b = base.get((spec.task, spec.shift, spec.policy, spec.seed))
        if b is not None:
            pooled[spec.alpha].append((bool(b["success_any"]), bool(res["success_any"])))
            cells[spec.alpha].add(spec.cell)
    out = []
    for alpha in sorted(pooled):
        d = paired_difference(pooled[alpha])
        out.append({"alpha": alpha, "cells": len(cells[alpha]), "pairs": d.n, "diff": d.diff, "low": d.low,
                    "high": d.high, "b": d.b, "c": d.c, "p": mcnemar_p(pooled[alpha])})
    return out


def broken_scene(shift: str) -> str:
    """The scene with the spurious cue placed at random that goes with a training scene: train ->
    cue_broken, beacon -> beacon_cue_broken, wide_faint -> wide_faint_cue_broken."""
    return "cue_broken" if shift == "train" else f"{shift}_cue_broken"


def cue_cost(results) -> list[dict]:
    """What breaking the cue costs the base policy: its episodes on a training scene paired by seed with
    the same seeds on that scene's cue-broken twin (broken - training, Newcombe's paired 95% interval,
    exact McNemar p; b: pairs won on the training scene only, c: on the broken scene only)."""
    base = {(s.task, s.policy, s.shift, s.seed): r for s, r in results if s.method == "base"}
    scenes = sorted({(task, policy, shift) for task, policy, shift, _ in base})
    out = []
    for task, policy, shift in scenes:
        broken = broken_scene(shift)
        pairs = [(bool(r["success_any"]), bool(base[task, policy, broken, seed]["success_any"]))
                 for (t, p, s, seed), r in base.items()
                 if (t, p, s) == (task, policy, shift) and (task, policy, broken, seed) in base]
        if not pairs:
            continue
        d = paired_difference(pairs)
        out.append({"task": task, "policy": policy, "scene": shift, "broken": broken, "pairs": d.n,
                    "train_rate": sum(a for a, _ in pairs) / d.n, "broken_rate": sum(b for _, b in pairs) / d.n,
                    "diff": d.diff, "low": d.low, "high": d.high, "b": d.b, "c": d.c, "p": mcnemar_p(pairs)})
    return out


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
    from tabulate import tabulate

    return ("### Every paired PCD cell, pooled by alpha (GT masks, beta = 0)\n\n"
            + tabulate(pooled_table_rows(rows), POOLED_HEADERS, tablefmt="github")
            + "\n\nEach PCD episode paired with the base episode of its task, scene, policy and seed; cells share "
              "policies and seeds, so this summarises the store rather than testing one cell.\n")


def pooled_data(store_path: str | Path) -> list[dict]:
    store = ResultStore(store_path, readonly=True)
    try:
        return pooled_by_alpha(store.results())
    finally:
        store.close()


def episode_seconds(res: dict) -> float:
    """One finished episode's time in its simulator worker: steps x (env + mask + policy) + reset."""
    t = res.get("timings_ms", {})
    per_step = sum(t.get(k, 0.0) for k in ("env_ms", "mask_ms", "policy_ms"))
    return (res["steps"] * per_step + t.get("reset_ms", 0.0)) / 1e3


def study_data(store: ResultStore, sweep: dict) -> dict:
    study = study_kind(sweep.get("study"))
    counts = store.sweep_counts(sweep["name"])
    results = store.sweep_results(sweep["name"])
    return {"name": sweep["name"], "study": sweep.get("study") or "main", "title": sweep_title(sweep),
            "x_label": study.x_label, "x_repeats": repeats_column(study.x), "plot": study.plot,
            "counts": dict(counts), "total": sum(counts.values()), "episodes": len(results),
            "episode_hours": sum(episode_seconds(r) for _, r in results) / 3600,
            "predicted": study.predict is not None, "cue_cost": cue_cost(results),
            "rows": study_rows(results, study, _saliency(store), sweep.get("config"))}


def _saliency(store: ResultStore) -> dict[str, float]:
    """trial id -> mean saliency mass inside the task objects (original frames), from `pcd saliency`."""
    out = {}
    for path in store.path.with_suffix(".artifacts").glob("*.saliency.json"):
        value = json.loads(path.read_text()).get("mass_in_objects", {}).get("original")
        if value is not None:
            out[path.name.split(".")[0]] = value
    return out


def report_data(store_path: str | Path) -> list[dict]:
    store = ResultStore(store_path, readonly=True)
    try:
        sweeps = store.sweeps()
        if sweeps:
            return [study_data(store, s) for s in sweeps]
        # A store written before sweeps were recorded: one main-table study per sweep name.
        names = sorted(r[0] for r in store.db.execute("SELECT DISTINCT sweep FROM trials"))
        study = STUDIES.get("main")
        return [{"name": n, "study": "main", "title": study.title, "x_label": study.x_label, "plot": study.plot,
                 "predicted": False,
                 "counts": dict(store.counts(n)), "total": sum(store.counts(n).values()),
                 "rows": study_rows(store.results(n), study)} for n in names]
    finally:
        store.close()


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
        out.append([r["task"], r["shift"], r["policy"], r["method"], _label(r["x"]), r["setting"], predicted,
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
    from tabulate import tabulate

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
                                                     tablefmt="github") + "\n" if data.get("cue_cost") else ""))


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
    w.writerow([*CELL_FIELDS, "x", "setting", "series", "any_k", "any_n", "any_rate", "any_low", "any_high", "final_k",
                "final_rate", "final_low", "final_high", "gain_any", "p_any", "gain_final", "p_final", "diff_any",
                "diff_any_low", "diff_any_high", "p_holm_any", "predicted", "pairs",
                "mask_failure_rate", "pcd_fallback", "policy_ms", "step_ms", "policy_rss_mb", "saliency_in_objects",
                *(f"{k}_ms" for k in BUDGET)])
    for r in data["rows"]:
        a, f = r["any_step"], r["final_step"]
        w.writerow([*(r[k] for k in CELL_FIELDS), r["x"], r["setting"], r["series"], a["k"], a["n"], a["rate"],
                    a["low"], a["high"], f["k"], f["rate"], f["low"], f["high"], r["gain_any"], r["p_any"],
                    r["gain_final"], r["p_final"], *_diff_cells(r.get("diff_any")), r.get("p_holm_any"),
                    r.get("predicted"), r["pairs"], r["mask_failure_rate"], r["pcd_fallback"],
                    r["policy_ms"], r["step_ms"], r["policy_rss_mb"], r["saliency_in_objects"],
                    *((r["budget_ms"] or {}).get(k) for k in BUDGET)])
    return buf.getvalue()


def _diff_cells(d: dict | None) -> list:
    return [None, None, None] if d is None else [d["diff"], d["low"], d["high"]]


# -- plots -----------------------------------------------------------------------------------------
def chart_series(data: dict) -> dict:
    """What the plots (matplotlib here, Chart.js in the dashboard) draw: per series, x labels and any-step
    rates with their CI, plus the series' base rate."""
    series: dict[str, dict] = {}
    for r in data["rows"]:
        if r["method"] == "base" and data["plot"] == "line":
            continue  # drawn as the series' dashed base line
        s = series.setdefault(r["series"], {"x": [], "rate": [], "low": [], "high": [], "policy_ms": [],
                                            "rss_mb": []})
        s["x"].append(_label(r["x"]))
        s["rate"].append(r["any_step"]["rate"])
        s["low"].append(r["any_step"]["low"])
        s["high"].append(r["any_step"]["high"])
        s["policy_ms"].append(r["policy_ms"])
        s["rss_mb"].append(r["policy_rss_mb"])
    bases = {}  # one dashed line per series (a series is one task, scene and policy in the line studies)
    for r in data["rows"]:
        if r["method"] == "base":
            bases.setdefault(r["series"], r["any_step"]["rate"])
    return {"series": series, "base": bases}


def plot(data: dict, out_stem: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cs = chart_series(data)
    fig, ax = plt.subplots(figsize=(7, 4))
    if data["plot"] == "line":
        # curves only: a series with one x (e.g. a main-table cell the study shares) is in the table
        curves = {k: s for k, s in cs["series"].items() if len(s["x"]) > 1} or cs["series"]
        for name, s in curves.items():
            xs = [float(x) for x in s["x"]]
            order = sorted(range(len(xs)), key=xs.__getitem__)
            xs = [xs[i] for i in order]
            (line,) = ax.plot(xs, [s["rate"][i] for i in order], marker="o", label=name)
            ax.fill_between(xs, [s["low"][i] for i in order], [s["high"][i] for i in order], alpha=0.2)
            if name in cs["base"]:  # the series' base: dashed, in its colour
                ax.axhline(cs["base"][name], linestyle="--", linewidth=1, color=line.get_color())
        ax.set_ylabel("success, any step (dashed: base)")
    elif data["plot"] == "overhead":
        labels = sorted({x for s in cs["series"].values() for x in s["x"]})
        width = 0.8 / max(len(cs["series"]), 1)
        for i, (name, s) in enumerate(cs["series"].items()):
            vals = [s["policy_ms"][s["x"].index(x)] if x in s["x"] else 0 for x in labels]
            ax.bar([j + i * width for j in range(len(labels))], vals, width, label=name)
        ax.set_xticks([j + width * (len(cs["series"]) - 1) / 2 for j in range(len(labels))], labels)
        ax.set_ylabel("policy ms per decision")
    else:
        labels = list(dict.fromkeys(x for s in cs["series"].values() for x in s["x"]))
        width = 0.8 / max(len(cs["series"]), 1)
        for i, (name, s) in enumerate(cs["series"].items()):
            idx = [s["x"].index(x) if x in s["x"] else None for x in labels]
            rate = [s["rate"][k] if k is not None else math.nan for k in idx]
            err = [[(s["rate"][k] - s["low"][k]) if k is not None else 0 for k in idx],
                   [(s["high"][k] - s["rate"][k]) if k is not None else 0 for k in idx]]
            ax.bar([j + i * width for j in range(len(labels))], rate, width, yerr=err, capsize=3, label=name)
        ax.set_xticks([j + width * (len(cs["series"]) - 1) / 2 for j in range(len(labels))], labels, rotation=15)
        ax.set_ylabel("success, any step")
    ax.set_xlabel(data["x_label"])
    if data["plot"] != "overhead":
        ax.set_ylim(0, 1.05)
    ax.set_title(data["title"], fontsize=10)
    ax.legend(fontsize=7)
    return save_figure(fig, out_stem)


def save_figure(fig, out_stem: Path, tight: bool = True) -> list[Path]:
    """PNG and SVG beside each other; the figure is closed. ``tight=False``: keep the figure's own
    layout (a figure legend, which tight_layout does not make room for)."""
    import matplotlib.pyplot as plt

    if tight:
        fig.tight_layout()
    paths = [out_stem.with_suffix(".png"), out_stem.with_suffix(".svg")]
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)
    return paths


def write_report(store_path: str | Path, out_dir: str | Path) -> list[Path]:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    studies = report_data(store_path)
    for data in studies:
        stem = out_dir / _safe(data["name"])
        for suffix, text in ((".md", markdown(data)), (".tex", latex(data)), (".csv", csv_text(data))):
            stem.with_suffix(suffix).write_text(text)
            written.append(stem.with_suffix(suffix))
        if data["rows"]:
            written += plot(data, stem)
    from orchestrator import reliance

    checks = reliance.reliance_data(store_path)
    if checks:
        stem = out_dir / "object_reliance"
        for suffix, text in ((".md", reliance.markdown(checks)), (".csv", reliance.csv_text(checks))):
            stem.with_suffix(suffix).write_text(text)
            written.append(stem.with_suffix(suffix))
        written += reliance.plot(checks, stem)
        (out_dir / "object_reliance.json").write_text(json.dumps(checks, indent=1))
        written.append(out_dir / "object_reliance.json")
    pooled = pooled_data(store_path)
    if pooled:
        (out_dir / "pooled_by_alpha.md").write_text(pooled_markdown(pooled))
        written.append(out_dir / "pooled_by_alpha.md")
    (out_dir / "report.json").write_text(json.dumps({"studies": studies, "pooled_by_alpha": pooled}, indent=1,
                                                    default=str))
    (out_dir / "README.md").write_text("\n".join([reliance.markdown(checks)] * bool(checks)
                                                 + [pooled_markdown(pooled)] * bool(pooled)
                                                 + [markdown(d) for d in studies]))
    return written + [out_dir / "report.json", out_dir / "README.md"]


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)
