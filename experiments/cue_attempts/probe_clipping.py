"""How often the carry probe's expert directions are saturated (clipped to +-1), per carry frame.

The figures workers/diagnostics/reliance.py's docstring and RESULTS.md (section 2, "The check at another frame")
quote: on attempt 11's visible scenes with the beacon at random, over 60 seeds,

    python experiments/cue_attempts/probe_clipping.py --shift beacon_cue_broken --seeds 60 --steps 27,30,33

prints, per frame, the share of seeds whose object direction is clipped in x and in y, and the spread
(std over seeds) of the object and cue directions. Probe frames come from workers/diagnostics/reliance.py, the
check's own code; no policy runs.
"""

from __future__ import annotations

import argparse

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="move_near")
    ap.add_argument("--shift", default="beacon_cue_broken")
    ap.add_argument("--seeds", type=int, default=60)
    ap.add_argument("--steps", default="27,30,33")
    args = ap.parse_args()

    from workers.diagnostics.reliance import collect_probes
    from workers.runtime import ensure_render_env, set_threads
    from workers.simulators.maniskill import ManiSkillSimulator

    ensure_render_env()
    set_threads(1)
    sim = ManiSkillSimulator(args.task, shift=args.shift)
    try:  # every frame of a seed from its one expert rollout
        probes = collect_probes(sim, range(args.seeds), carry_step=[int(s) for s in args.steps.split(",")])
    finally:
        sim.close()
    for step in sorted({f.step for f in probes}):
        obj = np.array([f.object_dir for f in probes if f.step == step])
        cue = np.array([f.cue_dir for f in probes if f.step == step])
        clipped = (np.abs(obj) > 0.999).mean(axis=0)
        print(f"step {step}: object clipped x {clipped[0]:.0%} y {clipped[1]:.0%}; "
              f"std object {obj.std(axis=0).round(2)}, cue {cue.std(axis=0).round(2)}")


if __name__ == "__main__":
    main()
