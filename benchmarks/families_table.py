"""Base success of each policy per task and scene, one column per policy, from a store written by
configs/families/*.yaml: python benchmarks/families_table.py runs/families.sqlite"""

from __future__ import annotations

import sys

from orchestrator.report.data import report_data


def main(store: str) -> None:
    cells = {(r["task"], r["shift"], r["policy"]): r["any_step"] for d in report_data(store) for r in d["rows"]}
    policies = sorted({p for _, _, p in cells})
    keys = sorted({(t, s) for t, s, _ in cells}, key=lambda k: (k[0], k[1] != "train", k[1]))
    print("| task | scene | " + " | ".join(policies) + " |")
    print("|---|---|" + "---|" * len(policies))
    for task, scene in keys:
        out = []
        for p in policies:
            a = cells.get((task, scene, p))
            out.append("-" if a is None else
                       f"{100 * a['rate']:.0f}% [{100 * a['low']:.0f}, {100 * a['high']:.0f}] ({a['k']}/{a['n']})")
        print(f"| {task} | {scene} | " + " | ".join(out) + " |")


if __name__ == "__main__":
    main(sys.argv[1])
