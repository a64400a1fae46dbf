"""The plots `pcd report` writes (matplotlib, PNG and SVG), and the series the dashboard's Chart.js draws."""

from __future__ import annotations

import math
from pathlib import Path

from orchestrator.methods import method
from orchestrator.report.cells import label


def chart_series(data: dict) -> dict:
    """What the plots (matplotlib here, Chart.js in the dashboard) draw: per series, x labels and any-step
    rates with their CI, plus the series' base rate."""
    series: dict[str, dict] = {}
    for r in data["rows"]:
        if method(r["method"]).baseline and data["plot"] == "line":
            continue  # drawn as the series' dashed base line
        s = series.setdefault(r["series"], {"x": [], "rate": [], "low": [], "high": [], "policy_ms": [],
                                            "rss_mb": []})
        s["x"].append(label(r["x"]))
        s["rate"].append(r["any_step"]["rate"])
        s["low"].append(r["any_step"]["low"])
        s["high"].append(r["any_step"]["high"])
        s["policy_ms"].append(r["policy_ms"])
        s["rss_mb"].append(r["policy_rss_mb"])
    bases = {}  # one dashed line per series (a series is one task, scene and policy in the line studies)
    for r in data["rows"]:
        if method(r["method"]).baseline:
            bases.setdefault(r["series"], r["any_step"]["rate"])
    return {"series": series, "base": bases}


def plot(data: dict, out_stem: Path) -> list[Path]:
    import matplotlib  # lazy: matplotlib (about a second), only where a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: matplotlib (about a second), only where a figure is drawn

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
    import matplotlib.pyplot as plt  # lazy: matplotlib (about a second), only where a figure is drawn

    if tight:
        fig.tight_layout()
    paths = [out_stem.with_suffix(".png"), out_stem.with_suffix(".svg")]
    # no date and fixed element ids: the same store gives the same SVG, byte for byte
    with plt.rc_context({"svg.hashsalt": "pcd-report"}):
        for p in paths:
            fig.savefig(p, dpi=120, metadata={"Date": None} if p.suffix == ".svg" else None)
    plt.close(fig)
    return paths
