"""Where in an episode does PCD win or lose? Paired episodes (base vs PCD, GT masks, same seeds) on a
tabletop task, each scored by phase: grasped the picked object, carried it within 5 cm (xy) of the
place target while holding it, released it, succeeded.

Usage: python benchmarks/pcd_phases.py --task move_near --policy checkpoints/diffusion_multitask \
           --seeds 20 --alpha 1.0
"""

from __future__ import annotations

import argparse

import numpy as np

from workers.runtime import ensure_render_env, set_threads


def episode(sim, agent, seed: int, alpha: float) -> dict:
    from workers.maskers import Track2Mask
    from workers.pcd.build import policy_decoder

    env = sim.unwrapped
    stage = env.stages[0]
    dec = policy_decoder(agent.policy, alpha, seed)
    obs = sim.reset(seed)
    masker = Track2Mask()
    masker.reset(obs, sim.instruction, sim.task_objects)
    out = {"grasped": False, "carried": False, "released": False, "success": False}
    for _ in range(sim.max_steps):
        masked = masker.mask(obs).masked if alpha > 0 else None
        action, _ = agent.act(obs, masked, sim.instruction, dec)
        obs, success, done = sim.step(action)
        held = bool(env.agent.is_grasping(env.actors[stage.pick])[0])
        gap = np.linalg.norm((env.actors[stage.pick].pose.p[0, :2] - env.actors[stage.place].pose.p[0, :2]).numpy())
        out["grasped"] |= held
        out["carried"] |= held and gap < 0.05 + (env.near_offset if stage.relation == "near" else 0.0)
        out["released"] |= out["carried"] and not held
        out["success"] |= bool(success)
        if done:
            break
    out["gap_cm"] = 100 * float(gap)
    out["pick_z_cm"] = 100 * float(env.actors[stage.pick].pose.p[0, 2])
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="move_near")
    ap.add_argument("--policy", default="checkpoints/diffusion_multitask")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--alpha", type=float, default=1.0)
    ap.add_argument("--shift", default="train")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--per-seed", action="store_true", help="also print each episode's end state")
    args = ap.parse_args()
    ensure_render_env()
    set_threads(1)
    from workers.pcd.build import agent_for
    from workers.policies import checkpoint_family, load_policy
    from workers.simulators.maniskill import ManiSkillSimulator

    agent = agent_for(load_policy(checkpoint_family(args.policy), args.policy))
    sim = ManiSkillSimulator(args.task, shift=args.shift)
    rows = {m: [] for m in ("base", f"pcd a={args.alpha:g}")}
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        for (name, r), alpha in zip(rows.items(), (0.0, args.alpha), strict=True):
            r.append(episode(sim, agent, seed, alpha))
            if args.per_seed:
                e = r[-1]
                print(f"seed {seed} {name}: success {e['success']}, grasped {e['grasped']}, picked object "
                      f"{e['gap_cm']:.1f} cm (xy) from the target's centre at {e['pick_z_cm']:.1f} cm height")
    sim.close()
    print(f"{args.task}/{args.shift}, {args.policy}, {args.seeds} paired seeds: share of episodes reaching each phase")
    print("| method | grasped | carried to target | released there | success |")
    print("|---|---|---|---|---|")
    for name, r in rows.items():
        print(f"| {name} | " + " | ".join(f"{np.mean([e[k] for e in r]):.0%}"
                                         for k in ("grasped", "carried", "released", "success")) + " |")


if __name__ == "__main__":
    main()
