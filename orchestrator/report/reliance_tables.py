"""The object-reliance check's tables and plot (what `pcd reliance` stored: orchestrator/reliance.py runs
it), for `pcd report` and the dashboard."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from tabulate import tabulate

from orchestrator.report.figures import save_figure
from orchestrator.store import ResultStore
from workers.diagnostics.reliance import CARRY_STEP
from workers.simulators.tasks.cards import CARDS

KIND = "object_reliance"


def probe_label(r: dict) -> str:
    """``carry@27``, ``reach@0``, ``carry@30 +tcp``: the probe, its frame and the fit's control (older
    results: the defaults)."""
    carries = r["task"] not in CARDS or CARDS[r["task"]].shifts  # a task that moves an object: probed mid-carry
    label = r.get("probe") or (f"carry@{CARRY_STEP}" if carries else "reach@0")
    return label + ("" if r.get("control", "none") == "none" else f" +{r['control']}")


CONDITIONS = ("original", "masked")  # then pcd_<alpha>, in the stored order


def reliance_data(store_path: str | Path) -> list[dict]:

    store = ResultStore(store_path, readonly=True)
    try:
        return store.diagnostics(KIND)
    finally:
        store.close()


def _ci(f: dict | None) -> str:
    return "-" if f is None else f"{f['w']:+.2f} [{f['lo']:+.2f}, {f['hi']:+.2f}]"


def table_rows(results: list[dict]) -> list[list[str]]:
    rows = []
    for r in results:
        for cond, fit in r["fits"].items():
            first = cond == "original"
            div = r["divergence_w1"]
            rows.append([r["task"], r["shift"], r["policy"], str(r["seeds"]), probe_label(r), cond,
                         _ci(fit["object"]), _ci(fit["cue"]), f"{fit['r2']:.2f}",
                         f"{div['mean']:.3f} [{div['lo']:.3f}, {div['hi']:.3f}]" if first else "",
                         (r["flag"] or ("uses object" + (" and cue" if r["uses_cue"] else ""))) if first else ""])
    return rows


HEADERS = ["task", "scene", "policy", "seeds", "probe frame", "image / decoding", "object weight [95% CI]",
           "cue weight [95% CI]", "R²", "W1(p, p_masked) [95% CI]", "verdict"]


SETTING_HEADERS = ["probe frame", "family", "checked", "use the object", "use object and cue", "setting"]
RETIRED = ("retired: added after results; its cue weight does not predict the closed-loop cue cost "
           "(scripts/reliance_validity.py)")


def retired(label: str) -> bool:
    """The check's own settings are the first carry frame (27) and pick_cube's reach, without a control;
    every other frame and the gripper control came after the record's first results."""
    return label not in (f"carry@{CARRY_STEP}", "reach@0")


def setting_rows(results: list[dict]) -> list[list[str]]:
    """Per check setting (probe frame and control) and family: how many (task, scene, policy) checks,
    how many use the object, and which use both; the verdict can change with the setting (README)."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in results:
        groups.setdefault((probe_label(r), r["family"]), []).append(r)
    rows = []
    for (label, family), rs in sorted(groups.items()):
        both = sorted(f"{r['task']}/{r['shift']}/{r['policy']}" for r in rs if r["uses_object"] and r["uses_cue"])
        rows.append([label, family, str(len(rs)), str(sum(r["uses_object"] for r in rs)), ", ".join(both) or "none",
                     RETIRED if retired(label) else "the check's"])
    return rows


def markdown(results: list[dict]) -> str:

    if not results:
        return ""
    return ("### Object reliance (pre-study check, `pcd reliance`)\n\n"
            + tabulate(setting_rows(results), SETTING_HEADERS, tablefmt="github")
            + "\n\nPer check setting and family: the checks stored, how many find the object used, and which "
              "(task/scene/policy) use both object and cue. Every check:\n\n"
            + tabulate(table_rows(results), HEADERS, tablefmt="github")
            + "\n\nThe policy's xy action at a probe frame, regressed on the expert's action toward the true object "
              "and toward where the spurious cue says it is (weight 1 = follows it fully), on the original image, "
              "the object-masked image and with PCD; 95% percentile-bootstrap intervals over seeds. An object "
              "weight whose interval reaches 0 means PCD has nothing to amplify. W1: mean Wasserstein distance "
              "between p and p_masked over the xy dims (action units).\n")


def csv_text(results: list[dict]) -> str:

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["task", "shift", "policy", "family", "seeds", "probe", "condition", "object_w", "object_lo",
                "object_hi", "cue_w", "cue_lo", "cue_hi", "r2", "divergence_w1", "action_change", "flag"])
    for r in results:
        for cond, fit in r["fits"].items():
            cue = fit["cue"] or {"w": None, "lo": None, "hi": None}
            w.writerow([r["task"], r["shift"], r["policy"], r["family"], r["seeds"], probe_label(r), cond,
                        fit["object"]["w"], fit["object"]["lo"], fit["object"]["hi"], cue["w"], cue["lo"], cue["hi"],
                        fit["r2"], r["divergence_w1"]["mean"], r["action_change"]["mean"], r["flag"] or ""])
    return buf.getvalue()


def plot(results: list[dict], out_stem: Path) -> list[Path]:
    """Object and cue weights per condition (original, masked, PCD at each alpha), one line per task/policy."""
    import matplotlib  # lazy: matplotlib (about a second), only where a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: matplotlib (about a second), only where a figure is drawn

    rows = -(-len(results) // 3)  # the legend, three entries a row, below the axes
    legend_in = 0.125 * rows + 0.9  # inches of legend and x labels under the axes
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.2 + legend_in), sharey=True)
    for ax, which in zip(axes, ("object", "cue"), strict=True):
        for r in results:
            conds = [c for c in r["fits"] if r["fits"][c][which] is not None]
            if not conds:
                continue
            w = [r["fits"][c][which]["w"] for c in conds]
            err = [[r["fits"][c][which]["w"] - r["fits"][c][which]["lo"] for c in conds],
                   [r["fits"][c][which]["hi"] - r["fits"][c][which]["w"] for c in conds]]
            ax.errorbar(range(len(conds)), w, yerr=err, marker="o", capsize=3,
                        label=f"{r['task']}/{r['shift']}/{r['policy']} ({probe_label(r)})")
            ax.set_xticks(range(len(conds)), conds)
        ax.axhline(0, color="gray", linewidth=1)
        ax.set_title(f"{which} weight (95% CI)", fontsize=10)
        ax.set_xlabel("image / decoding")
    axes[0].set_ylabel("weight on the direction (1 = follows it)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=6, frameon=False)
    fig.subplots_adjust(bottom=legend_in / (3.2 + legend_in), top=1 - 0.35 / (3.2 + legend_in), wspace=0.08)
    return save_figure(fig, out_stem, tight=False)
