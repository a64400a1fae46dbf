"""Scripted-expert success per task (any-step and final-step), training scenes and optionally shifts.

``--google``: the Pick Coke Can scene's expert (SIMPLER's Google-robot scenes are not project tasks yet,
workers/simulators/google_scenes.py), over ``--episodes`` of its 75 placements spread evenly (all three
orientations), any-step and final-step success per orientation; the assets from MS_ASSET_DIR.

Usage: python benchmarks/expert_success.py [--episodes 20] [--shifts train cue_broken ...] [--google]
"""

from __future__ import annotations

import argparse

from workers.runtime import ensure_render_env, set_threads


def google_pick_coke_can(episodes: int) -> None:
    import gymnasium as gym
    import mani_skill.envs  # noqa: F401  (after the render env)

    from workers.simulators import brdf_lut, google_robot, google_scenes

    brdf_lut.install()
    env = gym.make("PCDGooglePickCokeCan-v1", obs_mode="rgb+segmentation", render_mode="rgb_array",
                   sim_backend="cpu", render_backend="cpu", control_mode=google_robot.CONTROL_MODE, num_envs=1)
    u = env.unwrapped
    placements = len(google_scenes.CAN_GRID) * len(google_scenes.CAN_ORIENTATIONS)
    counts: dict[str, list[int]] = {}
    for i in range(episodes):
        episode = round(i * placements / episodes)
        env.reset(seed=episode, options={"episode_id": episode})
        act, hits, success = google_scenes.pick_coke_can_expert(u), False, False
        for t in range(80):  # SIMPLER's horizon
            _, _, _, _, info = env.step(act(None, t))
            success = bool(info["success"][0])
            hits |= success
        c = counts.setdefault(u.orientation, [0, 0, 0])
        c[0], c[1], c[2] = c[0] + hits, c[1] + success, c[2] + 1
    env.close()
    print("| scene | orientation | any-step | final-step |\n| --- | --- | --- | --- |")
    for orientation, (hit, final, n) in counts.items():
        print(f"| PCDGooglePickCokeCan-v1 | {orientation} | {hit}/{n} | {final}/{n} |")
    total = [sum(c[k] for c in counts.values()) for k in range(3)]
    print(f"| PCDGooglePickCokeCan-v1 | all | {total[0]}/{total[2]} | {total[1]}/{total[2]} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--tasks", nargs="*")
    ap.add_argument("--shifts", nargs="*", default=["train"])
    ap.add_argument("--google", action="store_true", help="the Pick Coke Can scene's expert instead")
    args = ap.parse_args()
    ensure_render_env()
    set_threads(1)
    if args.google:
        google_pick_coke_can(args.episodes)
        return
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
