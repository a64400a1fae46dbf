"""Does the token `reference` preset compute the authors' OpenVLA PCD? Counted on rendered frames.

On real pick_cube frames (the base policy's own rollouts, every 5th step) with ground-truth masks and
Telea inpainting, each PCD variant's action is compared with a plain re-derivation of the authors'
algorithm from the policy's own logits: two independent greedy decodes (original image, masked image),
each fed its own argmax tokens, combined as (1+a)*s - a*s_masked on dims 0-5, gripper from the original
decode, per-dim argmax. Prints, per alpha, the frames where each variant's action (and gripper token)
differs from it: `independent` (the reference preset now), `mixed` (what it was: the original decode fed
PCD's tokens), `chosen` (the default preset's conditioning, raw scores).

    python scripts/token_reference_parity.py [--checkpoint checkpoints/ar_pick_cube] [--frames 60]
"""

from __future__ import annotations

import argparse

import numpy as np

from workers.runtime import ensure_render_env, set_threads


def greedy_rows(next_logits, num_dims: int) -> np.ndarray:
    """One greedy decode of one image: per dim the logits row given the decode's own earlier argmax."""
    prefix, rows = np.zeros((1, 0), dtype=np.int64), []
    for _ in range(num_dims):
        row = next_logits(prefix)[0]
        rows.append(row)
        prefix = np.concatenate([prefix, [[int(np.argmax(row))]]], axis=1)
    return np.stack(rows)


def authors_tokens(policy, obs, masked, instruction: str, alpha: float) -> np.ndarray:
    s = greedy_rows(policy.session([obs], instruction), policy.num_dims)
    s_m = greedy_rows(policy.session([masked], instruction), policy.num_dims)
    combined = [(1 + alpha) * s[d] - alpha * s_m[d] if d < 6 else s[d] for d in range(policy.num_dims)]
    return np.array([int(np.argmax(r)) for r in combined])


def frames(policy, sim, masker, count: int, every: int = 5):
    """(obs, masked obs) pairs from the base policy's own rollouts, seed after seed."""
    from workers.pcd import TokenContrastConfig
    from workers.pcd.token_agent import PCDTokenAgent

    agent, out, seed = PCDTokenAgent(policy), [], 0
    while len(out) < count:
        obs = sim.reset(seed)
        masker.reset(obs, sim.instruction, sim.task_objects)
        for t in range(sim.max_steps):
            res = masker.mask(obs)
            if t % every == 0 and res.ok and len(out) < count:
                out.append((obs, res.masked))
            action, _ = agent.act(obs, None, sim.instruction, TokenContrastConfig(alpha=0.0))
            obs, _, done = sim.step(action)
            if done:
                break
        seed += 1
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default="checkpoints/ar_pick_cube")
    ap.add_argument("--task", default="pick_cube")
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--alphas", default="0.2,0.8,1,3")
    args = ap.parse_args()
    ensure_render_env()
    set_threads(1)
    from workers.contract import action_to_tokens
    from workers.maskers import Track2Mask, Track2MaskConfig
    from workers.pcd import TokenContrastConfig
    from workers.pcd.token_agent import PCDTokenAgent
    from workers.policies import load_policy
    from workers.simulators.maniskill import ManiSkillSimulator

    policy = load_policy("ar", args.checkpoint)
    sim = ManiSkillSimulator(args.task, image_size=policy.cfg.image_size)
    pairs = frames(policy, sim, Track2Mask(Track2MaskConfig()), args.frames)
    agent = PCDTokenAgent(policy)
    print(f"{len(pairs)} frames of {args.task}, {args.checkpoint}; frames whose action (gripper token) differs "
          "from the authors' algorithm re-derived from the policy's logits")
    print(f"{'alpha':>6} {'independent (reference)':>24} {'mixed (old reference)':>22} {'chosen (raw scores)':>20}")
    for alpha in (float(a) for a in args.alphas.split(",")):
        counts = {p: [0, 0] for p in ("independent", "mixed", "chosen")}
        for obs, masked in pairs:
            want = authors_tokens(policy, obs, masked, sim.instruction, alpha)
            for prefix in counts:
                cfg = TokenContrastConfig(alpha=alpha, prefix=prefix, safe=False)
                got = action_to_tokens(agent.act(obs, masked, sim.instruction, cfg)[0], policy.num_bins)
                counts[prefix][0] += not np.array_equal(got, want)
                counts[prefix][1] += int(got[6] != want[6])
        cells = [f"{a} ({g})" for a, g in counts.values()]
        print(f"{alpha:6g} {cells[0]:>24} {cells[1]:>22} {cells[2]:>20}")
    sim.close()


if __name__ == "__main__":
    main()
