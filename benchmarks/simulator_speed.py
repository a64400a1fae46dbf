"""Simulator cost per task and camera size: make, reset, steps/s with rgb+segmentation, RSS.

Each (task, size) runs in its own subprocess so memory is per worker and shader caches are warm
alike. SIMPLER's Bridge scenes render at their own camera (640x480, whatever --sizes says); their assets come
from MS_ASSET_DIR.
SIMPLER's Google-robot scenes are not project tasks yet (workers/simulators/google_scenes.py): ``--google`` runs
them by env id at their own camera (640x512), small random actions, their assets from MS_ASSET_DIR.
Usage: python benchmarks/simulator_speed.py [--tasks ...] [--sizes 64 128] [--steps 60] [--google]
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


GOOGLE_SCENES = ("PCDGooglePickCokeCan-v1", "PCDGoogleMoveNear-v1", "PCDGoogleOpenDrawer-v1", "PCDGoogleCloseDrawer-v1",
                 "PCDGoogleAppleDrawer-v1")


def one_google(env_id: str, steps: int) -> dict:
    import gymnasium as gym
    import numpy as np
    import psutil

    from workers.runtime import ensure_render_env, set_threads

    ensure_render_env(reexec=False)
    set_threads(1)
    import mani_skill.envs  # noqa: F401  (after the render env)

    from workers.simulators import brdf_lut, google_robot, google_scenes  # noqa: F401  (registers the scenes)

    brdf_lut.install()
    t0 = time.perf_counter()
    env = gym.make(env_id, obs_mode="rgb+segmentation", render_mode="rgb_array", sim_backend="cpu",
                   render_backend="cpu", control_mode=google_robot.CONTROL_MODE, num_envs=1)
    make_s = time.perf_counter() - t0
    resets = []
    for episode in range(5):
        t = time.perf_counter()
        obs, _ = env.reset(seed=episode, options={"episode_id": episode})
        resets.append(time.perf_counter() - t)
    rng = np.random.default_rng(0)
    t = time.perf_counter()
    for _ in range(steps):
        obs, *_ = env.step(np.concatenate([rng.uniform(-0.01, 0.01, 6), [0.0]]).astype(np.float32))
    step_s = (time.perf_counter() - t) / steps
    frame = obs["sensor_data"]["overhead_camera"]["rgb"].shape
    rss = psutil.Process().memory_info().rss / 2**20
    env.close()
    return {"task": env_id, "size": f"{frame[2]}x{frame[1]}", "make_s": make_s,
            "reset_ms": 1e3 * float(np.median(resets)), "steps_per_s": 1 / step_s, "rss_mb": rss}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="*")
    ap.add_argument("--sizes", nargs="*", type=int, default=[64, 128])
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--google", action="store_true", help="SIMPLER's Google-robot scenes, by env id")
    ap.add_argument("--one", nargs=2)
    args = ap.parse_args()
    if args.one:
        task, size = args.one
        print(json.dumps(one_google(task, args.steps) if task in GOOGLE_SCENES else one(task, int(size), args.steps)))
        return
    from workers.runtime import ensure_render_env

    ensure_render_env()
    from workers.simulators.tasks import offline_tasks

    rows = []
    tasks = args.tasks if args.tasks is not None else [] if args.google else offline_tasks()
    runs = [(t, size) for t in tasks for size in args.sizes] + [(e, 0) for e in GOOGLE_SCENES if args.google]
    for task, size in runs:
        out = subprocess.run([sys.executable, __file__, "--one", task, str(size), "--steps", str(args.steps)],
                             capture_output=True, text=True, check=True)
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
        r = rows[-1]
        print(f"| {r['task']} | {r['size']} | {r['make_s']:.1f} | {r['reset_ms']:.0f} | "
              f"{r['steps_per_s']:.1f} | {r['rss_mb']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
