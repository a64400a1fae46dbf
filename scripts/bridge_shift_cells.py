"""The cells of the pre-registered Bridge shift study (#43), computed from the Bridge study's store by its rule,
and the study config written from them.

The rule (configs/preregistered/bridge_shift.md), on the base alone: a (task, policy, shift) cell of
``results/bridge.sqlite`` is selected where the base, on seeds 0-99 of the checkpoints the Bridge study config
names now,
- succeeds (any step) on at least 10% of the shifted scene's seeds, and
- succeeds on the shifted scene at least 10 points less often than on its own training scenes.

    python scripts/bridge_shift_cells.py            # the table of every shift cell and the rule's verdict
    python scripts/bridge_shift_cells.py --write    # also (re)write configs/preregistered/bridge_shift.yaml

The config has, per (task, policy) pair with a selected cell, the primary sub-grid (base, and PCD with the
``exact`` preset at alpha 0.2 with GT masks and with the placebo mask, on that pair's selected shifts) and
then the secondary sub-grids (the default preset at alpha 0.2; ``exact`` at alpha 1 and its placebo). Its
``primary`` scale runs the primary sub-grids alone, into the same store.
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

SEEDS = range(100)
MIN_SHIFTED = 0.10  # the shifted scene's base success, at least
MIN_COST = 0.10  # training-scene base success less shifted-scene base success, at least
ALPHA = 0.2
OUT = ROOT / "configs" / "preregistered" / "bridge_shift.yaml"


def base_rates(results) -> dict[tuple[str, str, str], tuple[int, int]]:
    """(task, policy, shift) -> (successes, seeds) of the base on seeds 0-99."""
    cells: dict = defaultdict(lambda: [0, 0])
    for s, r in results:
        if s.method == "base" and s.seed in SEEDS:
            c = cells[(s.task, s.policy, s.shift)]
            c[0] += bool(r["success_any"])
            c[1] += 1
    return {k: tuple(v) for k, v in cells.items()}


def select(rates: dict) -> list[dict]:
    """Every shift cell with the rule's verdict (``selected``) and the figures it read."""
    out = []
    for (task, policy, shift), (k, n) in sorted(rates.items()):
        if shift == "train" or (task, policy, "train") not in rates:
            continue
        tk, tn = rates[(task, policy, "train")]
        rate, train = k / n, tk / tn
        out.append(dict(task=task, policy=policy, shift=shift, rate=rate, train=train, seeds=n, train_seeds=tn,
                        selected=n == len(SEEDS) and tn == len(SEEDS) and rate >= MIN_SHIFTED
                        and train - rate >= MIN_COST - 1e-12))
    return out


def table(cells: list[dict]) -> list[str]:
    rows = ["| task | policy | shift | base, training scenes | base, shifted | cost, points | selected |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for c in cells:
        rows.append(f"| {c['task']} | {c['policy']} | {c['shift']} | {100 * c['train']:.0f}% ({c['train_seeds']}) | "
                    f"{100 * c['rate']:.0f}% ({c['seeds']}) | {100 * (c['train'] - c['rate']):+.0f} | "
                    f"{'yes' if c['selected'] else 'no'} |")
    return rows


def study_config(cells: list[dict], policies: dict[str, str]) -> dict:
    """The study config: primary sub-grids first (one per task and policy), then the secondary ones."""
    pairs: dict = defaultdict(list)
    for c in cells:
        if c["selected"]:
            pairs[(c["task"], c["policy"])].append(c["shift"])
    masks = {"tracker": ["gt"], "inpainter": ["telea"]}
    primary, secondary = [], []
    for (task, policy), shifts in sorted(pairs.items()):
        who = {"tasks": [task], "policies": [policy], "shift": shifts}
        primary.append({**who, "method": ["base", "pcd"], "alpha": [ALPHA], "annotator": ["gt", "placebo"], **masks,
                        "decoder_preset": ["exact"]})
        secondary.append({**who, "method": ["pcd"], "alpha": [ALPHA], "annotator": ["gt"], **masks,
                          "decoder_preset": ["default"]})
        secondary.append({**who, "method": ["pcd"], "alpha": [1.0], "annotator": ["gt", "placebo"], **masks,
                          "decoder_preset": ["exact"]})
    tasks = sorted({t for t, _ in pairs})
    used = sorted({p for _, p in pairs})
    # the smoke scale (the tests): one episode of the first primary sub-grid, on its first shift
    smoke = primary[0]
    smoke_scale = {"episodes": 1, "tasks": smoke["tasks"], "policies": smoke["policies"], "subgrids": [0],
                   "shifts": smoke["shift"][:1]}
    return {"name": "bridge_shift", "study": "bridge_shift", "store": "results/bridge_shift.sqlite",
            "tasks": tasks, "policies": {p: policies[p] for p in used}, "subgrids": primary + secondary,
            "episodes": len(SEEDS), "resources": {"simulators": 2}, "tracking": {"wandb": "auto"},
            "scales": {"primary": {"subgrids": list(range(len(primary))), "store": "results/bridge_shift.sqlite"},
                       "smoke": smoke_scale}}


HEADER = """\
# #43, pre-registered (configs/preregistered/bridge_shift.md): PCD where the paper makes its claim, on the
# Bridge scene shifts that cost each family's base success. Written by `python scripts/bridge_shift_cells.py
# --write` from results/bridge.sqlite's base (the rule is in that script and in the .md); do not edit by hand.
# Sub-grids 0 .. {last}: the primary arms (base, PCD exact alpha 0.2 with GT masks, its placebo), one per task and
# policy with that pair's selected shifts; the rest: the secondary arms (default preset at alpha 0.2; exact at
# alpha 1 and its placebo). Every arm runs seeds 0-99, paired with the base of its own cell.
#   pcd sweep configs/preregistered/bridge_shift.yaml --scale primary   the primary arms
#   pcd sweep configs/preregistered/bridge_shift.yaml                   then the secondary ones
#   python scripts/bridge_shift_table.py                                the pre-registered tables
"""


class _NoAliases(yaml.SafeDumper):
    """Every list written out in full (no &id anchors): the config is read by people too."""

    def ignore_aliases(self, data):
        return True


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", default=str(ROOT / "results" / "bridge.sqlite"))
    ap.add_argument("--config", default=str(ROOT / "configs" / "studies" / "bridge.yaml"))
    ap.add_argument("--shifted-store", help="read the shifted scenes' base from this store instead (the training "
                                            "scenes' base stays --store's): results/bridge_shifted_base.sqlite, "
                                            "the re-run after the background-photo fix")
    ap.add_argument("--write", action="store_true", help=f"write {OUT.relative_to(ROOT)}")
    args = ap.parse_args()
    from bridge_table import by_checkpoint

    from orchestrator.store import ResultStore

    store = ResultStore(args.store, readonly=True)
    results = by_checkpoint(store.results("study_bridge"), args.config, every=False)
    store.close()
    if args.shifted_store:
        shifted = ResultStore(args.shifted_store, readonly=True)
        results = [(s, r) for s, r in results if s.shift == "train"] + \
            [(s, r) for s, r in by_checkpoint(shifted.results("study_bridge"), args.config, every=False)
             if s.shift != "train"]
        shifted.close()
    cells = select(base_rates(results))
    print("\n".join(table(cells)))
    chosen = [c for c in cells if c["selected"]]
    print(f"\n{len(chosen)} of {len(cells)} shift cells selected "
          f"(shifted base >= {100 * MIN_SHIFTED:.0f}%, cost >= {100 * MIN_COST:.0f} points, seeds 0-99)")
    if args.write:
        policies = yaml.safe_load(Path(args.config).read_text())["policies"]
        cfg = study_config(cells, policies)
        n_primary = cfg["scales"]["primary"]["subgrids"][-1]
        OUT.write_text(HEADER.format(last=n_primary) + yaml.dump(cfg, Dumper=_NoAliases, sort_keys=False, width=120,
                                                                 default_flow_style=None))
        print(f"wrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
