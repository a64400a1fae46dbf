"""Per-decision latency: base vs PCD (GT mask + Telea + contrast), and one batch of 2 vs two calls.

Variants run interleaved, round by round, on the same real frames, so machine noise hits them alike.
Prints medians and ratios to base. Usage: python benchmarks/decision_latency.py [--rounds 200]
"""

from __future__ import annotations

import argparse
import statistics
import time

from workers.runtime import ensure_render_env, set_threads


def diffusion_variants(checkpoint: str, masker, sim) -> dict:
    """KDE-PM with N = 24: base (N samples of one image), PCD (2N in one batch), CFG (guided)."""
    from pathlib import Path

    if not (Path(checkpoint) / "config.json").is_file():
        return {}
    from workers.pcd import KDEConfig
    from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding
    from workers.policies import load_policy

    agent, instr = PCDSampleAgent(load_policy("diffusion", checkpoint)), sim.instruction

    def masked(obs):
        masker.reset(obs, instr, sim.task_objects)
        return masker.mask(obs).masked

    return {
        "diffusion base (N=24)": lambda o: agent.act(o, None, instr, SampleDecoding(kde=KDEConfig(alpha=0.0))),
        "diffusion pcd (2N batch)": lambda o: agent.act(o, masked(o), instr, SampleDecoding(kde=KDEConfig(alpha=1.0))),
        "diffusion cfg (w=1.5)": lambda o: agent.act(o, masked(o), instr, SampleDecoding(cfg_weight=1.5)),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=200)
    ap.add_argument("--checkpoint", default="checkpoints/ar_pick_cube")
    ap.add_argument("--diffusion", default="checkpoints/diffusion_pick_cube")
    args = ap.parse_args()
    ensure_render_env()
    set_threads(1)

    from workers.maskers import Track2Mask
    from workers.pcd import TokenContrastConfig
    from workers.pcd.token_agent import PCDTokenAgent
    from workers.pcd.tokens import decode_autoregressive
    from workers.policies import load_policy
    from workers.simulators.maniskill import ManiSkillSimulator

    sim = ManiSkillSimulator("pick_cube")
    frames = [sim.reset(seed) for seed in range(8)]
    policy = load_policy("ar", args.checkpoint)
    agent, masker = PCDTokenAgent(policy), Track2Mask()
    base_cfg, pcd_cfg = TokenContrastConfig(alpha=0.0), TokenContrastConfig(alpha=1.0)
    instr = sim.instruction

    def base(obs):
        agent.act(obs, None, instr, base_cfg)

    def pcd_batched(obs):
        masker.reset(obs, instr, sim.task_objects)
        agent.act(obs, masker.mask(obs).masked, instr, pcd_cfg)

    def pcd_two_calls(obs):  # the reference's layout: two separate decodes, then the contrast
        masker.reset(obs, instr, sim.task_objects)
        masked = masker.mask(obs).masked
        decode_autoregressive(policy.session([obs], instr), 7, base_cfg, with_masked=False)
        decode_autoregressive(policy.session([masked], instr), 7, base_cfg, with_masked=False)

    def mask_only(obs):
        masker.reset(obs, instr, sim.task_objects)
        masker.mask(obs)

    variants = {"base": base, "pcd (1 batch of 2)": pcd_batched, "pcd (2 separate calls)": pcd_two_calls,
                "mask + inpaint only": mask_only}
    variants.update(diffusion_variants(args.diffusion, masker, sim))
    times = {k: [] for k in variants}
    for fn in variants.values():  # warm-up
        fn(frames[0])
    for r in range(args.rounds):
        obs = frames[r % len(frames)]
        for name, fn in variants.items():
            t0 = time.perf_counter()
            fn(obs)
            times[name].append(1e3 * (time.perf_counter() - t0))
    print(f"decision latency, 1 torch thread, {args.rounds} rounds, median ms (ratio to its family's base)")
    for name, ts in times.items():
        base_ms = statistics.median(times["diffusion base (N=24)" if name.startswith("diffusion") else "base"])
        med = statistics.median(ts)
        print(f"  {name:26s} {med:7.2f} ms  ({med / base_ms:4.2f}x)")
    sim.close()


if __name__ == "__main__":
    main()
