"""Simulator cost per task and camera size: make, reset, steps/s with rgb+segmentation, RSS.

Each (task, size) runs in its own subprocess so memory is per worker and shader caches are warm
alike. SIMPLER's Bridge scenes render at their own camera (640x480, whatever --sizes says); their assets come
from MS_ASSET_DIR.
Usage: python benchmarks/simulator_speed.py [--tasks ...] [--sizes 64 128] [--steps 60]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time


def one(task: str, size: int, steps: int) -> dict:
    import numpy as np
    import psutil

    from workers.runtime import ensure_render_env, set_threads

    ensure_render_env(reexec=False)
    set_threads(1)
    from workers.simulators.maniskill import ManiSkillSimulator

    t0 = time.perf_counter()
    sim = ManiSkillSimulator(task, image_size=size)
    make_s = time.perf_counter() - t0
    resets = []
    for seed in range(5):
        t = time.perf_counter()
        obs = sim.reset(seed)
        resets.append(time.perf_counter() - t)
    try:
        act = sim.expert()
    except NotImplementedError:  # a task without a scripted expert
        rng = np.random.default_rng(0)

        def act(obs, k):
            return np.concatenate([rng.uniform(-0.01, 0.01, 6), [1.0]]).astype(np.float32)
    t = time.perf_counter()
    for k in range(steps):
        obs, _, _ = sim.step(act(obs, k))
    step_s = (time.perf_counter() - t) / steps
    rss = psutil.Process().memory_info().rss / 2**20
    sim.close()
    frame = obs.images[sim.task.camera].shape
    return {"task": task, "size": f"{frame[1]}x{frame[0]}", "make_s": make_s,
            "reset_ms": 1e3 * float(np.median(resets)), "steps_per_s": 1 / step_s, "rss_mb": rss}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="*")
    ap.add_argument("--sizes", nargs="*", type=int, default=[64, 128])
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--one", nargs=2)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one[0], int(args.one[1]), args.steps)))
        return
    from workers.runtime import ensure_render_env

    ensure_render_env()
    from workers.simulators.tasks import offline_tasks

    rows = []
    for task in args.tasks or offline_tasks():
        for size in args.sizes:
            out = subprocess.run([sys.executable, __file__, "--one", task, str(size), "--steps", str(args.steps)],
                                 capture_output=True, text=True, check=True)
            rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
            r = rows[-1]
            print(f"| {r['task']} | {r['size']} | {r['make_s']:.1f} | {r['reset_ms']:.0f} | "
                  f"{r['steps_per_s']:.1f} | {r['rss_mb']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
