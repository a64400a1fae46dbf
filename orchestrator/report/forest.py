"""A study's answer in one picture: the forest plot. One row per arm cell, PCD (or CFG) minus the base of its own
task, scene and policy in points, on the seeds they share, with Newcombe's paired 95% interval; the placebo row
sits right under the PCD row it controls; a cell Holm-significant at 0.05 over the study is marked; one panel per
alpha (CFG's cells in a panel of their own).

``forest(rows)`` computes it from the cell rows (orchestrator.report.cells.summarise); ``pcd report`` draws it
with matplotlib (``plot``), the dashboard's study page with the same numbers on a canvas (dashboards/static).
"""

from __future__ import annotations

from pathlib import Path

from orchestrator.methods import method
from orchestrator.report.figures import save_figure

HOLM = 0.05


def _facet(r: dict) -> str:
    m = method(r["method"])
    return f"α={r['alpha']:g}" if m.contrasts else m.arm


def forest(rows: list[dict]) -> list[dict]:
    """Rows with a paired difference to the base, each: facet (the α panel), label (series and arm), diff, low,
    high (points), pairs, lost, won, holm p, significant, placebo. Sorted by facet, series, arm, the placebo
    right after its arm."""
    out = []
    for r in rows:
        d = r.get("diff_any")
        if method(r["method"]).baseline or d is None:
            continue
        placebo = r.get("annotator") == "placebo"
        arm = str(r["x"]).replace(" placebo", "")
        out.append({"facet": _facet(r), "series": r["series"], "arm": arm,
                    "label": f"{r['x']} · {r['series']}", "diff": 100 * d["diff"], "low": 100 * d["low"],
                    "high": 100 * d["high"], "pairs": r.get("pairs"), "lost": d["b"], "won": d["c"],
                    "p_holm": r.get("p_holm_any"), "placebo": placebo,
                    "significant": r.get("p_holm_any") is not None and r["p_holm_any"] < HOLM})
    facets = {f: i for i, f in enumerate(sorted({x["facet"] for x in out}, key=_facet_order))}
    return sorted(out, key=lambda x: (facets[x["facet"]], x["series"], x["arm"], x["placebo"]))


def _facet_order(f: str):
    return (0, float(f[2:])) if f.startswith("α=") else (1, 0.0)


def verdict(rows: list[dict]) -> str:
    """The study's one-line answer: how many arm cells moved success, Holm-corrected, and which way."""
    cells = [f for f in forest(rows) if not f["placebo"]]
    if not cells:
        return "no arm cell has base trials on the same seeds yet"
    up = [f for f in cells if f["significant"] and f["diff"] > 0]
    down = [f for f in cells if f["significant"] and f["diff"] < 0]
    placebo = [f for f in forest(rows) if f["placebo"] and f["significant"]]
    parts = [f"{len(up)} of {len(cells)} arm cells better than the base, {len(down)} worse (Holm p < {HOLM:g})"]
    if up or down:
        best = max(up + down, key=lambda f: abs(f["diff"]))
        parts.append(f"largest: {best['label']} {best['diff']:+.0f} pts [{best['low']:+.0f}, {best['high']:+.0f}]")
    if placebo:
        parts.append(f"{len(placebo)} placebo cells significant too")
    return "; ".join(parts)


def plot(rows: list[dict], out_stem: Path) -> list[Path]:
    """``<stem>_forest.png`` and ``.svg``; nothing where no cell has a paired difference."""
    import matplotlib  # lazy: matplotlib is the report's, and takes a second to import

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: matplotlib (about a second), only where a figure is drawn


    data = forest(rows)
    if not data:
        return []
    facets = list(dict.fromkeys(d["facet"] for d in data))
    height = max(2.5, 0.28 * max(sum(d["facet"] == f for d in data) for f in facets) + 1.2)
    label_in = 0.055 * max(len(d["label"]) for d in data)  # inches of tick labels at 7 pt, so tight_layout fits
    fig, axes = plt.subplots(1, len(facets), figsize=((3.5 + label_in) * len(facets), height), squeeze=False,
                             sharex=True)
    for ax, facet in zip(axes[0], facets, strict=True):
        these = [d for d in data if d["facet"] == facet][::-1]  # matplotlib's y grows upwards
        for y, d in enumerate(these):
            colour = "#999999" if d["placebo"] else ("#d62728" if d["significant"] else "#1f77b4")
            ax.plot([d["low"], d["high"]], [y, y], color=colour, linewidth=1.5)
            ax.plot([d["diff"]], [y], marker="D" if d["significant"] else "o", color=colour, markersize=5)
        ax.axvline(0, color="black", linewidth=0.8)
        ax.set_yticks(range(len(these)), [d["label"] for d in these], fontsize=7)
        ax.set_xlabel("success − base, points (paired 95% CI)")
        ax.set_title(facet, fontsize=10)
    fig.suptitle("◆ red: Holm p < 0.05; grey: placebo mask", fontsize=8)
    return save_figure(fig, out_stem.with_name(out_stem.name + "_forest"))
