"""Does the policy use the object? First-frame check over seeded scenes: regress the policy's xy
action on the expert's xy action (which points at the true cube), for the original and for the
object-masked image. A weight near 0 means the policy ignores the object, and PCD (which contrasts
original vs masked) then has nothing to amplify. Also the mean |action(original) - action(masked)|.

Usage: python benchmarks/object_reliance.py [--seeds 40]
"""

from __future__ import annotations

import argparse

import numpy as np

from workers.runtime import ensure_render_env, set_threads


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=40)
    args = ap.parse_args()
    ensure_render_env()
    set_threads(1)
    from workers.maskers import Track2Mask
    from workers.pcd import KDEConfig, TokenContrastConfig
    from workers.pcd.plugin import PCDTokenAgent
    from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding
    from workers.policies import load_policy
    from workers.simulators.maniskill import ManiSkillSimulator

    sim = ManiSkillSimulator("pick_cube")
    agents = {"ar": (PCDTokenAgent(load_policy("ar", "checkpoints/ar_pick_cube")), TokenContrastConfig(alpha=0.0)),
              "diffusion": (PCDSampleAgent(load_policy("diffusion", "checkpoints/diffusion_pick_cube")),
                            SampleDecoding(kde=KDEConfig(alpha=0.0)))}
    rows = {k: {"orig": [], "masked": []} for k in agents}
    expert = []
    for seed in range(args.seeds):
        obs = sim.reset(seed)
        expert.append(sim.expert()(obs, 0)[:2])
        masker = Track2Mask()
        masker.reset(obs, sim.instruction, sim.task_objects)
        masked = masker.mask(obs).masked
        for name, (agent, dec) in agents.items():
            rows[name]["orig"].append(agent.act(obs, None, sim.instruction, dec)[0][:2])
            rows[name]["masked"].append(agent.act(masked, None, sim.instruction, dec)[0][:2])
    e = np.array(expert)
    print(f"first-step xy action vs the expert's (which points at the cube), {args.seeds} seeds")
    print("| policy | image | slope x | slope y | corr x | corr y | mean abs(orig - masked) |")
    print("|---|---|---|---|---|---|---|")
    for name, r in rows.items():
        o, m = np.array(r["orig"]), np.array(r["masked"])
        for label, a in (("original", o), ("masked", m)):
            slope = [np.polyfit(e[:, d], a[:, d], 1)[0] for d in range(2)]
            with np.errstate(invalid="ignore", divide="ignore"):  # a constant action has no correlation: nan
                corr = [np.corrcoef(e[:, d], a[:, d])[0, 1] for d in range(2)]
            diff = np.abs(o - m).mean() if label == "masked" else 0.0
            print(f"| {name} | {label} | {slope[0]:.2f} | {slope[1]:.2f} | {corr[0]:.2f} | {corr[1]:.2f} | "
                  f"{diff:.3f} |")
    sim.close()


if __name__ == "__main__":
    main()
