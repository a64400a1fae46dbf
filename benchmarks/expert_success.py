"""Scripted-expert success per task (any-step and final-step), training scenes and optionally shifts.

Usage: python benchmarks/expert_success.py [--episodes 20] [--shifts train cue_broken ...]
"""

from __future__ import annotations

import argparse

from workers.runtime import ensure_render_env, set_threads


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--tasks", nargs="*")
    ap.add_argument("--shifts", nargs="*", default=["train"])
    args = ap.parse_args()
    ensure_render_env()
    set_threads(1)
    from workers.simulators.maniskill import ManiSkillSimulator
    from workers.simulators.recorder import DEMO_SEED_OFFSET
    from workers.simulators.tasks import load_tasks, offline_tasks

    print("| task | shift | any-step | final-step |\n| --- | --- | --- | --- |")
    for task in args.tasks or offline_tasks():
        for shift in args.shifts if load_tasks().get(task).shifts else ["train"]:
            sim = ManiSkillSimulator(task, shift=shift)
            any_ok = final_ok = 0
            for i in range(args.episodes):
                obs, act, success, hits = sim.reset(DEMO_SEED_OFFSET + i), sim.expert(), False, False
                for t in range(sim.max_steps):
                    obs, success, done = sim.step(act(obs, t))
                    hits |= success
                    if done:
                        break
                any_ok += hits
                final_ok += success
            sim.close()
            n = args.episodes
            print(f"| {task} | {shift} | {any_ok}/{n} | {final_ok}/{n} |", flush=True)


if __name__ == "__main__":
    main()
