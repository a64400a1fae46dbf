"""The replica benchmark, per policy family, in one run:

1. per-decision latency, base vs +PCD, interleaved rounds: the policy alone (the masked image given),
   and PCD with the masker's cost added (GT annotation and tracking, Telea inpainting: the median
   ``mask()`` on 40 rendered pick_cube frames);
2. peak memory, base vs +PCD: each (family, method) in a fresh interpreter (``subprocess``, so fork +
   exec), peak and current RSS from /proc/self/status (VmHWM, VmRSS: the exec'd image's own; getrusage's
   ru_maxrss keeps the parent's high-water mark across exec, which made every child read >= 600 MB),
   after loading the policy and after 30 decisions, and a control child that loads nothing;
3. throughput with dynamic batching on (max_batch = K, 2 ms window) vs off (max_batch 1) under K = 2
   and 4 concurrent simulators, --repeats times each (median and range of on/off). Simulators are
   emulated by coroutines that "step" for --env-ms (the measured ManiSkill step, rendering included,
   runs in other processes on a real cluster) and then ask the replica's DynamicBatcher for a PCD
   decision; decisions/s over all K is the figure.

Observations are random 128 px images (latency does not depend on pixel content). Checkpoints: the
shipped multi-task ones when present, else the pick-cube ones, else random weights of the default
config (said in the output). Usage: python benchmarks/policy_replica.py [--rounds 60] [--steps 40]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
INSTR = "pick up the red cube"


def checkpoint(family: str, tmp: Path) -> tuple[str, str]:
    for name in (f"{family}_multitask", f"{family}_pick_cube"):
        if (ROOT / "checkpoints" / name / "config.json").is_file():
            return str(ROOT / "checkpoints" / name), name
    import torch

    from workers.policies.base import write_checkpoint
    from workers.policies.flow.configuration import FlowPolicyConfig
    from workers.policies.flow.modeling import FlowPolicyNet

    assert family == "flow", family
    torch.manual_seed(0)
    net = FlowPolicyNet(FlowPolicyConfig())
    write_checkpoint(tmp, "flow", net.cfg.to_dict(), net.state_dict(), {"note": "random weights (benchmark)"})
    return str(tmp), "random weights, default config"


def obs(seed: int, step: int = 0):
    from workers.simulators.base import Observation

    rng = np.random.default_rng(seed)
    return Observation(images={"base_camera": rng.integers(0, 255, (128, 128, 3), dtype=np.uint8)},
                       proprio=rng.normal(size=5).astype(np.float32), step=step)


def agent_and_decoders(family: str, ckpt: str):
    from workers.pcd import KDEConfig, TokenContrastConfig
    from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding
    from workers.pcd.token_agent import PCDTokenAgent
    from workers.policies import load_policy

    policy = load_policy(family, ckpt)
    if family == "ar":
        return PCDTokenAgent(policy), TokenContrastConfig(alpha=0.0), TokenContrastConfig(alpha=1.0)
    return PCDSampleAgent(policy), SampleDecoding(kde=KDEConfig(alpha=0.0)), SampleDecoding(kde=KDEConfig(alpha=1.0))


def masking_ms(frames: int = 40) -> float:
    """Median per-step cost of the quickstart's masker (GT annotation and tracking, Telea) on rendered
    pick_cube frames (random actions from seed 0)."""
    from workers.maskers import Track2Mask, Track2MaskConfig
    from workers.runtime import ensure_render_env
    from workers.simulators.maniskill import ManiSkillSimulator

    ensure_render_env(reexec=False)
    sim = ManiSkillSimulator("pick_cube")
    rng = np.random.default_rng(0)
    observations = [sim.reset(seed=0)]
    for _ in range(frames):
        observations.append(sim.step(rng.uniform(-1, 1, 7))[0])
    sim.close()
    masker = Track2Mask(Track2MaskConfig())
    masker.reset(observations[0], INSTR, sim.task_objects)
    times = []
    for o in observations[1:]:
        t0 = time.perf_counter()
        masker.mask(o)
        times.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(times)


def latency(family: str, ckpt: str, rounds: int) -> dict:
    agent, base, pcd = agent_and_decoders(family, ckpt)
    times = {"base": [], "pcd": []}
    o, m = obs(0), obs(1)
    for _ in range(3):
        agent.act(o, m, INSTR, pcd)
    for r in range(rounds):
        for name, masked, dec in (("base", None, base), ("pcd", m, pcd))[:: 1 if r % 2 else -1]:
            t0 = time.perf_counter()
            agent.act(o, masked, INSTR, dec)
            times[name].append(1e3 * (time.perf_counter() - t0))
    return {k: statistics.median(v) for k, v in times.items()}


def proc_status_mb(field: str) -> float:
    """VmHWM (peak) or VmRSS (now) of this process image, in MB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024
    raise KeyError(field)


def memory_child(family: str, ckpt: str, method: str) -> None:
    if family == "control":  # loads nothing: what a child's own figures are with no policy
        print(json.dumps({"loaded_mb": proc_status_mb("VmRSS"), "peak_mb": proc_status_mb("VmHWM")}))
        return
    from workers.runtime import set_threads

    set_threads(1)
    agent, base, pcd = agent_and_decoders(family, ckpt)
    loaded = proc_status_mb("VmRSS")
    o, m = obs(0), obs(1)
    for step in range(30):
        o = obs(step, step)
        agent.act(o, m if method == "pcd" else None, INSTR, pcd if method == "pcd" else base)
    print(json.dumps({"loaded_mb": loaded, "peak_mb": proc_status_mb("VmHWM")}))


def allocated_mb(family: str, ckpt: str, method: str) -> float:
    """MB that torch allocates during one decision (the profiler's CPU memory events; the sum of the
    allocations, a measure of activation memory that process RSS is too coarse to show)."""
    from torch.profiler import ProfilerActivity, profile

    agent, base, pcd = agent_and_decoders(family, ckpt)
    o, m = obs(0), obs(1)
    agent.act(o, m, INSTR, pcd)
    with profile(activities=[ProfilerActivity.CPU], profile_memory=True) as prof:
        agent.act(o, m if method == "pcd" else None, INSTR, pcd if method == "pcd" else base)
    return sum(max(e.self_cpu_memory_usage, 0) for e in prof.key_averages()) / 2**20


def memory(family: str, ckpt: str, method: str) -> dict:
    out = subprocess.run([sys.executable, __file__, "--memory-child", family, ckpt, method],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def throughput(family: str, ckpt: str, sims: int, batching: bool, steps: int, env_ms: float) -> dict:
    from workers.batching import BatchingConfig, DynamicBatcher

    agent, _, pcd = agent_and_decoders(family, ckpt)
    # As the sweep sets it: a batch closes when every simulator is in, or after the 2 ms window.
    cfg = BatchingConfig(max_batch=sims, max_wait_ms=2.0) if batching else BatchingConfig(max_batch=1)
    batcher = DynamicBatcher(agent.act_many, cfg)
    sizes = []

    async def simulator(k: int):
        for step in range(steps):
            await asyncio.sleep(env_ms / 1e3)
            _, info = await batcher.submit((obs(100 * k + step, step), obs(7), INSTR, pcd))
            sizes.append(info["batch_size"])

    async def run():
        await batcher.submit((obs(0), obs(7), INSTR, pcd))  # warm-up
        sizes.clear()
        t0 = time.perf_counter()
        await asyncio.gather(*(simulator(k) for k in range(sims)))
        return time.perf_counter() - t0

    wall = asyncio.run(run())
    return {"decisions_per_s": sims * steps / wall, "mean_batch": float(np.mean(sizes))}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=60)
    ap.add_argument("--steps", type=int, default=40, help="decisions per emulated simulator")
    ap.add_argument("--env-ms", type=float, default=30.0, help="emulated simulator step (ManiSkill: 23-36 ms)")
    ap.add_argument("--families", default="ar,diffusion,flow")
    ap.add_argument("--memory-child", nargs=3, metavar=("FAMILY", "CKPT", "METHOD"))
    ap.add_argument("--memory-only", action="store_true", help="skip latency and throughput")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each batching cell (median and range)")
    args = ap.parse_args()
    if args.memory_child:
        memory_child(*args.memory_child)
        return
    import tempfile

    from workers.runtime import set_threads

    set_threads(1)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for family in args.families.split(","):
            ckpt, label = checkpoint(family, Path(tmp))
            lat = None if args.memory_only else latency(family, ckpt, args.rounds)
            mem = {m: {**memory(family, ckpt, m), "alloc_mb": allocated_mb(family, ckpt, m)} for m in ("base", "pcd")}
            if args.memory_only:
                rows.append((family, label, None, mem, None))
                continue
            thr = {(k, b): [] for k in (2, 4) for b in (False, True)}
            for _ in range(args.repeats):  # off and on alternate, so that noise hits both alike
                for k, b in thr:
                    thr[k, b].append(throughput(family, ckpt, k, b, args.steps, args.env_ms))
            rows.append((family, label, lat, mem, thr))
    if not args.memory_only:
        mask = masking_ms()
        print(f"\nper-decision latency (median of {args.rounds} interleaved rounds, 1 torch thread); masking: "
              f"{mask:.2f} ms per step (GT + Telea, median over 40 rendered pick_cube frames)")
        print("| family | checkpoint | base ms | PCD ms | PCD / base | PCD + mask ms | (PCD + mask) / base |")
        print("|---|---|---|---|---|---|---|")
        for family, label, lat, _, _ in rows:
            print(f"| {family} | {label} | {lat['base']:.2f} | {lat['pcd']:.2f} | {lat['pcd'] / lat['base']:.2f}x | "
                  f"{lat['pcd'] + mask:.2f} | {(lat['pcd'] + mask) / lat['base']:.2f}x |")
    print("\npeak RSS (fresh process per cell; 'growth' = peak minus RSS right after loading the policy)")
    print("and torch's allocations during one decision (profiler)")
    print("| family | base peak MB | PCD peak MB | peak ratio | base growth MB | PCD growth MB | base alloc MB "
          "| PCD alloc MB | alloc ratio |")
    print("|---|---|---|---|---|---|---|---|---|")
    control = memory("control", "-", "-")
    print(f"| control (loads nothing) | {control['peak_mb']:.0f} | - | - | - | - | - | - | - |")
    for family, _, _, mem, _ in rows:
        b, p = mem["base"], mem["pcd"]
        print(f"| {family} | {b['peak_mb']:.0f} | {p['peak_mb']:.0f} | {p['peak_mb'] / b['peak_mb']:.2f}x | "
              f"{b['peak_mb'] - b['loaded_mb']:.1f} | {p['peak_mb'] - p['loaded_mb']:.1f} | {b['alloc_mb']:.1f} | "
              f"{p['alloc_mb']:.1f} | {p['alloc_mb'] / b['alloc_mb']:.2f}x |")
    if args.memory_only:
        return
    print(f"\nPCD decisions/s, dynamic batching off vs on ({args.steps} steps per emulated simulator, "
          f"{args.env_ms:.0f} ms env step; median of {args.repeats} runs, on/off per run paired in order)")
    print("| family | simulators | off dec/s | on dec/s | on / off (median) | on / off (range) | mean batch (on) |")
    print("|---|---|---|---|---|---|---|")
    for family, _, _, _, thr in rows:
        for k in (2, 4):
            off = [r["decisions_per_s"] for r in thr[k, False]]
            on = [r["decisions_per_s"] for r in thr[k, True]]
            ratios = [a / b for a, b in zip(on, off, strict=True)]
            print(f"| {family} | {k} | {statistics.median(off):.1f} | {statistics.median(on):.1f} | "
                  f"{statistics.median(ratios):.2f}x | {min(ratios):.2f}-{max(ratios):.2f}x | "
                  f"{statistics.median(r['mean_batch'] for r in thr[k, True]):.2f} |")


if __name__ == "__main__":
    main()
