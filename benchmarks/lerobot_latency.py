"""Decision latency of the LeRobot family: base vs PCD, one decision per action chunk (the authors' setting).

A LeRobot Diffusion Policy of the reproduction's shape (ResNet18, 96 px, crop 84, n_obs_steps 2, horizon 32,
n_action_steps 16, down_dims (64, 128, 256), DDIM 10 steps) served from the LeRobot venv, driven through
``PCDSampleAgent`` as a sweep drives it. Variants run interleaved, round by round, on the same frames:

- base: N = 24 chunks from the original window, the KDE mode of each executed element;
- PCD (one batch): the 2N samples of the original and masked windows in one batched call, KDE-PM over the
  executed chunk (16 x 7);
- PCD (two calls): the same, with the original and masked samples drawn in two calls, as the authors' port
  does (two sampling calls), to show what batching them saves.

The policy has random weights unless ``--checkpoint`` names one (latency does not depend on the weights).
Prints medians, and ratios to base. Usage: python benchmarks/lerobot_latency.py [--rounds 20] [--threads 1]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time

import numpy as np

from workers.pcd import KDEConfig
from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding
from workers.policies.lerobot.host import ROOT, lerobot_command, load_lerobot
from workers.simulators.base import Observation

INSTR = "put the spoon on the plate"


def _window(rng, step: int, masked: bool = False) -> Observation:
    def view(t):
        image = rng.integers(0, 255, (128, 128, 3), dtype=np.uint8)
        if masked:
            image[40:90, 40:90] = 127
        return Observation(images={"base_camera": image}, proprio=rng.random(5).astype(np.float32), step=t)

    return view(step).with_history((view(step - 1),))


class _TwoCalls:
    """The policy with the original and masked samples drawn in separate calls."""

    def __init__(self, policy):
        self.policy, self.observation_window = policy, policy.observation_window

    def sample_actions(self, obs_batch, instruction, n, seed):
        return np.concatenate([self.policy.sample_actions([o], instruction, n, seed) for o in obs_batch])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=20)
    ap.add_argument("--threads", type=int, default=1, help="torch threads in the LeRobot server")
    ap.add_argument("--checkpoint", default=None, help="a LeRobot pretrained_model folder (default: random weights)")
    args = ap.parse_args()
    checkpoint = args.checkpoint
    if checkpoint is None:
        tmp = tempfile.mkdtemp(prefix="lerobot_latency_")
        argv, env = lerobot_command("workers.policies.lerobot.scratch", tmp, "diffusion")
        subprocess.run(argv, env=env, cwd=ROOT, check=True, capture_output=True)
        checkpoint = f"{tmp}/diffusion"
    policy = load_lerobot(checkpoint, threads=args.threads)
    base_agent, two_calls = PCDSampleAgent(policy), PCDSampleAgent(_TwoCalls(policy))
    chunk = policy.metadata["horizon"]
    base = SampleDecoding(kde=KDEConfig(alpha=0.0), chunk_execution=chunk)
    pcd = SampleDecoding(kde=KDEConfig(alpha=1.0), chunk_execution=chunk)
    rng = np.random.default_rng(0)
    variants = {
        "base (N=24, per chunk)": lambda o, m: base_agent.act(o, None, INSTR, base),
        "pcd (2N in one batch)": lambda o, m: base_agent.act(o, m, INSTR, pcd),
        "pcd (2 sampling calls)": lambda o, m: two_calls.act(o, m, INSTR, pcd),
    }
    times: dict[str, list[float]] = {k: [] for k in variants}
    for fn in variants.values():  # warm-up
        fn(_window(rng, 1), _window(rng, 1, masked=True))
    for r in range(args.rounds):
        obs, masked = _window(rng, r + 1), _window(rng, r + 1, masked=True)
        for k, fn in variants.items():
            t0 = time.perf_counter()
            fn(obs, masked)
            times[k].append(1e3 * (time.perf_counter() - t0))
    policy.stop()
    med = {k: statistics.median(v) for k, v in times.items()}
    ref = med["base (N=24, per chunk)"]
    print(f"LeRobot Diffusion Policy, {args.threads} torch thread(s), {args.rounds} rounds, chunk of {chunk} "
          "executed open loop")
    print("| variant | median ms per decision | ms per executed step | x base |\n| --- | --- | --- | --- |")
    for k, m in med.items():
        print(f"| {k} | {m:.0f} | {m / chunk:.1f} | {m / ref:.2f} |")


if __name__ == "__main__":
    main()
