"""RESULTS.md's success-vs-alpha figure: one panel per policy family, one curve per policy, task and scene.

    python experiments/cue_attempts/results_figures.py experiments/cue_attempts/results.sqlite \\
        --out docs/results/success_vs_alpha

Every point is a cell's any-step success with its Wilson 95% interval; alpha 0 is the base. PCD cells are
the main setting only: GT masks, beta 0, every task object masked, the default decoder (the arms of the
pre-registered test with other knobs are left out). Curves are drawn for the product's policies (those in
checkpoints/) and the flow family's object-reading policy of the record (flow_multitask500), on every task
and scene where they have at least one PCD alpha at 100 or more episodes; pick_cube included. Cells at
different alphas share seeds within a curve, so the curves are paired comparisons drawn as rates: the
paired differences are in RESULTS.md's tables. The pre-registered test's store is left out on purpose:
its seeds are new, and mixing them into a curve whose other points are on seeds 0-199 would unpair it.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

POLICIES = ("ar_multitask", "diffusion_multitask", "flow_multitask", "diffusion_multitask_occluded9k",
            "diffusion_multitask_mostly_occluded", "diffusion_multitask_wide_faint", "flow_multitask500")
FAMILIES = (("ar", "token (OpenVLA-style)"), ("diffusion", "diffusion (Octo-style, KDE-PM)"),
            ("flow", "flow (π0-style, KDE-PM)"))
MIN_EPISODES = 100


def main_setting(spec) -> bool:
    from orchestrator.spec import decoder_knobs

    if spec.method == "base":
        return True
    return (spec.method == "pcd" and spec.annotator == "gt" and spec.beta == 0 and spec.strategy == "all"
            and decoder_knobs(spec) == "-")


def curves(stores: list[str]) -> dict[tuple, dict[float, list[bool]]]:
    """(family, policy, task, scene) -> alpha -> outcomes (alpha 0: the base), each trial counted once."""
    from orchestrator.store import ResultStore

    seen, out = set(), defaultdict(lambda: defaultdict(list))
    for path in stores:
        store = ResultStore(path, readonly=True)
        try:
            for spec, res in store.results():
                if spec.trial_id in seen or spec.policy not in POLICIES or not main_setting(spec):
                    continue
                seen.add(spec.trial_id)
                alpha = spec.alpha if spec.method == "pcd" else 0.0
                out[spec.family, spec.policy, spec.task, spec.shift][alpha].append(bool(res["success_any"]))
        finally:
            store.close()
    return {k: v for k, v in out.items()
            if 0.0 in v and any(a > 0 and len(x) >= MIN_EPISODES for a, x in v.items())}


def plot(data: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from orchestrator.report.stats import wilson

    fig, axes = plt.subplots(1, 3, figsize=(15, 8.2), sharey=True)
    for ax, (family, title) in zip(axes, FAMILIES, strict=True):
        mine = [(k, v) for k, v in sorted(data.items()) if k[0] == family]
        colours = plt.get_cmap("tab20")(range(len(mine)))
        for ((_, policy, task, scene), by_alpha), colour in zip(mine, colours, strict=True):
            alphas = sorted(by_alpha)
            rates = [wilson(sum(by_alpha[a]), len(by_alpha[a])) for a in alphas]
            line, = ax.plot(alphas, [100 * r.rate for r in rates], marker="o", lw=1.5, color=colour,
                            ls="--" if task == "pick_cube" else "-", label=f"{policy} · {task} · {scene}")
            ax.fill_between(alphas, [100 * r.low for r in rates], [100 * r.high for r in rates],
                            color=line.get_color(), alpha=0.12)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("α (0 = base)")
        ax.set_xticks([0, 0.2, 0.5, 1.0])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), frameon=False)
    axes[0].set_ylabel("any-step success, % (Wilson 95% band)")
    fig.suptitle("Success vs α, GT masks, every task object masked (dashed: pick_cube, no cue in the scene)",
                 fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    for ext in ("png", "svg"):
        fig.savefig(out.with_suffix(f".{ext}"), dpi=130)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("stores", nargs="+")
    ap.add_argument("--out", default="docs/results/success_vs_alpha")
    args = ap.parse_args(argv)
    data = curves(args.stores)
    for (fam, policy, task, scene), by_alpha in sorted(data.items()):
        cells = ", ".join(f"{a:g}: {sum(x)}/{len(x)}" for a, x in sorted(by_alpha.items()))
        print(f"{fam:9s} {policy:36s} {task:12s} {scene:22s} {cells}")
    plot(data, Path(args.out))
    print(f"wrote {args.out}.png and .svg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
