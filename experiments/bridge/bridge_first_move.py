"""Does a Bridge policy read the scene? Two checks behind docs/bridge.md's diagnosis (#29):

1. **First move per placement.** At the first frame of SIMPLER episodes whose carrot lies on either side of
   the gripper, each policy's first xyz move: a token policy's greedy action, a sample policy's mean of 24
   samples (the same noises on every placement). A policy that reads the image turns with the carrot; one
   that ignores it gives the same move everywhere.
2. **Open loop on the demonstrations** (``--demos``): mean absolute error of the base action against the
   expert's on every third frame of the first episodes of each task, beside the error of always answering 0.

    MS_ASSET_DIR=... python experiments/bridge/bridge_first_move.py [--policies ar_bridge diffusion_bridge flow_bridge]
        [--seeds 0 1 5 11 17 23] [--demos 3]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

TASKS = ("bridge_carrot_plate", "bridge_spoon_towel", "bridge_stack_cube")


def base_action(policy, obs, instruction: str, seed: int) -> np.ndarray:
    """The action the base method executes (the rollout's own agents, alpha 0)."""
    from workers.contract import is_token_policy
    from workers.pcd.config import KDEConfig, TokenContrastConfig
    from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding
    from workers.pcd.token_agent import PCDTokenAgent

    if is_token_policy(policy):
        return PCDTokenAgent(policy).act(obs, None, instruction, TokenContrastConfig(alpha=0.0))[0]
    return PCDSampleAgent(policy).act(obs, None, instruction, SampleDecoding(kde=KDEConfig(alpha=0.0), seed=seed))[0]


def first_moves(policies: dict, seeds: list[int]) -> None:
    from workers.contract import is_token_policy
    from workers.simulators.base import policy_view
    from workers.simulators.maniskill import ManiSkillSimulator

    sim = ManiSkillSimulator("bridge_carrot_plate")
    print("first xyz move (m) per placement: token = greedy action, sample = mean of 24 samples")
    for seed in seeds:
        obs = sim.reset(seed)
        carrot = np.asarray(sim.unwrapped.objs[sim.task.objects["carrot"]].pose.p)[0]
        line = [f"seed {seed:3d} carrot xy {np.round(carrot[:2], 3)}"]
        for name, policy in policies.items():
            view = policy_view(obs, policy.cfg.image_size)
            if is_token_policy(policy):
                move = base_action(policy, view, sim.instruction, seed)[:3]
            else:
                move = policy.sample_actions([view], sim.instruction, n=24, seed=1)[0][:, 0, :3].mean(0)
            line.append(f"{name} {np.round(move, 3)}")
        print(" | ".join(line), flush=True)


def open_loop(policies: dict, episodes: int) -> None:
    from workers.simulators.base import Observation

    frames = []
    for task in TASKS:
        for f in sorted((ROOT / ".cache" / "demos" / task).glob("episode_*.npz"))[:episodes]:
            d = np.load(f)
            frames += [(d["images"][t], d["proprio"][t], t, str(d["instruction"]), d["actions"][t])
                       for t in range(0, len(d["actions"]), 3)]
    if not frames:
        raise SystemExit("no Bridge demos under .cache/demos (scripts/train_bridge.sh records them)")
    zero = np.mean([np.abs(y) for *_, y in frames], axis=0)
    print(f"\nopen loop on {len(frames)} demo frames: mean |error| per dim (x y z roll pitch yaw gripper)")
    print(f"  answer 0        {np.round(zero, 4)}")
    for name, policy in policies.items():
        errs = [np.abs(base_action(policy, Observation(images={policy.cfg.cameras[0]: img}, proprio=p, step=t),
                                   instr, 1) - y) for img, p, t, instr, y in frames]
        print(f"  {name:15s} {np.round(np.mean(errs, axis=0), 4)}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--policies", nargs="+", default=["ar_bridge", "diffusion_bridge", "flow_bridge"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 5, 11, 17, 23])
    ap.add_argument("--demos", type=int, default=0, help="episodes per task for the open-loop check (0: skip)")
    args = ap.parse_args()
    import torch

    from workers.policies import checkpoint_family, load_policy
    from workers.runtime import ensure_render_env

    ensure_render_env()
    torch.set_num_threads(2)
    policies = {}
    for name in args.policies:
        path = str(ROOT / "checkpoints" / name)
        policies[name] = load_policy(checkpoint_family(path), path)
    first_moves(policies, args.seeds)
    if args.demos:
        open_loop(policies, args.demos)


if __name__ == "__main__":
    main()
