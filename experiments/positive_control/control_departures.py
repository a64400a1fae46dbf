"""Why the positive control's measurement departs from its prediction (#26): two measurements on the study's
own seeds, no new arm.

``chance``: how often a pure cue follower succeeds on cue-broken scenes, from the env's own scenes (the
target's and the cue-implied place's positions after reset) and the task's own success rule, beside the
figure the prediction used (its stand-in geometry, and the cue-implied place compared with the target
without the near offset the policy places with).

``perception``: what the control policy perceives in the carry phase (steps 27-36, where the place decides
the action), on the original image and on the masked image PCD contrasts it with: per episode, the carry
steps where it sees no marker (its cue belief becomes the broad prior, so even a cue-heavy mixture follows
the object), and the steps where it finds a place target in the masked image although the target is masked
out and its implied xy action lies more than 0.1 from the true one (the contrast then pushes the action
away from that phantom). The episode is re-run in process and its
outcome is checked against the study's stored one (the same seed gives the same episode).

    python experiments/positive_control/control_departures.py chance [--seeds 20000-20099]
    python experiments/positive_control/control_departures.py perception --task put_on_plate \\
        --policy control_token_pc000 --arm "PCD α=1 second" [--seeds 20000-20039] \\
        [--store results/positive_control.sqlite]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

TASKS = {"move_near": ("red_cube", "green_cube", "near"), "put_on_plate": ("red_cube", "plate", "on")}
RULE = {"near": 0.10, "on": 0.03}  # the envs' success radius (tasks/tabletop.py stage_success)
CARRY = range(27, 37)  # the control policy reads the place in these steps (workers/policies/control.py)
STUDY = "study_positive_control"
PHANTOM_GAP = 0.1  # a place found in the masked image whose implied xy action is this far from the true one


def seed_range(text: str) -> range:
    lo, _, hi = text.partition("-")
    return range(int(lo), int(hi or lo) + 1)


def chance(seeds: range) -> None:
    from workers.simulators.maniskill import ManiSkillSimulator

    print(f"A cue follower's success on cue_broken, seeds {seeds.start}-{seeds.stop - 1}:\n")
    print("| task | env's scenes, task's rule | env's scenes, the prediction's rule (no near offset) | "
          "the prediction's figure |")
    print("| --- | --- | --- | --- |")
    predicted = {"move_near": 0.125, "put_on_plate": 0.030}  # docs/positive_control_prediction.md
    for task, (_, place, relation) in TASKS.items():
        sim = ManiSkillSimulator(task, shift="cue_broken")
        rule_ok, raw_ok = [], []
        for seed in seeds:
            rule_ok.append(cue_follower_succeeds(sim, task, seed))
            target = sim.unwrapped.actors[place].pose.p.numpy()[0, :2]
            raw_ok.append(np.linalg.norm(np.asarray(sim.unwrapped.cue_goal, float) - target) < RULE[relation])
        sim.close()
        print(f"| {task} | {100 * np.mean(rule_ok):.1f}% | {100 * np.mean(raw_ok):.1f}% | "
              f"{100 * predicted[task]:.1f}% |")


def perception(task: str, policy_name: str, arm: str, seeds: range, store_path: str) -> None:
    from orchestrator.store import ResultStore
    from orchestrator.studies import _control_arm
    from workers.maskers import MASKERS
    from workers.pcd.build import agent_for, trial_decoder, trial_window
    from workers.policies import load_policy
    from workers.rollout import EpisodeSpec, rollout
    from workers.simulators.base import Observation
    from workers.simulators.maniskill import ManiSkillSimulator

    store = ResultStore(store_path, readonly=True)
    trials = {sp.seed: (sp, r) for sp, r in store.results(STUDY)
              if sp.task == task and sp.policy == policy_name and _control_arm(sp) == arm and sp.seed in seeds}
    checkpoint = next(c for n, c in store.sweeps()[0]["config"]["policies"].items() if n == policy_name)
    store.close()
    if not trials:
        raise SystemExit(f"no stored trials of {task} / {policy_name} / {arm!r} on seeds {seeds}")
    sim = ManiSkillSimulator(task, shift="cue_broken")
    rows = []
    for seed, (spec, stored) in sorted(trials.items()):
        policy = load_policy(spec.family, checkpoint)
        masker = MASKERS.get("track2mask")(**spec.masker_options({})) if spec.uses_masker else None
        res = rollout(sim, agent_for(policy), masker,
                      EpisodeSpec(seed=seed, decoder=trial_decoder(spec), use_masker=masker is not None,
                                  window=trial_window(spec), keep_frames=True))
        cam = policy.cfg.camera
        frames = res.frames[cam]
        no_cue = phantom = 0
        hidden = masker is not None and spec.annotator != "placebo"  # the place target is masked out
        for t in CARRY:
            if t >= res.steps:
                break
            obs = Observation(images={cam: frames["original"][t]}, proprio=res.frames["proprio"][t], step=t)
            (_, a_o), (_, a_c) = policy.beliefs(obs, sim.instruction)
            no_cue += a_c is None
            if hidden and a_o is not None:
                masked = Observation(images={cam: frames["masked"][t]}, proprio=res.frames["proprio"][t], step=t)
                a_phantom = policy.beliefs(masked, sim.instruction)[0][1]
                phantom += a_phantom is not None and np.abs(a_phantom[:2] - a_o[:2]).max() > PHANTOM_GAP
        rows.append({"seed": seed, "success": res.success_any, "stored": bool(stored["success_any"]),
                     "no_cue": no_cue, "phantom": phantom, "cue_ok": cue_follower_succeeds(sim, task, seed)})
    sim.close()
    same = sum(r["success"] == r["stored"] for r in rows)
    print(f"{task} / {policy_name} / {arm}: {len(rows)} episodes (seeds {min(trials)}-{max(trials)}); the re-run's "
          f"outcome equals the stored one in {same}\n")
    print("| episodes | n | success |")
    print("| --- | --- | --- |")
    groups = (("all", lambda r: True),
              ("the cue-implied place meets the task's rule (a cue follower succeeds)", lambda r: r["cue_ok"]),
              ("... it does not, marker seen in every carry step", lambda r: not r["cue_ok"] and not r["no_cue"]),
              ("... it does not, marker unseen in some carry step", lambda r: not r["cue_ok"] and r["no_cue"]),
              ("no phantom place in the masked image", lambda r: arm != "base" and not r["phantom"]),
              ("a phantom place in the masked image in some carry step", lambda r: r["phantom"] > 0))
    for label, pick in groups:
        group = [r for r in rows if pick(r)]
        if group:
            print(f"| {label} | {len(group)} | {sum(r['success'] for r in group)}/{len(group)} |")


def cue_follower_succeeds(sim, task: str, seed: int) -> bool:
    """Whether the place the cue implies meets the task's success rule in this seed's scene."""
    from workers.policies.control import ControlConfig

    _, place, relation = TASKS[task]
    sim.reset(seed)
    target = sim.unwrapped.actors[place].pose.p.numpy()[0, :2]
    landing = np.asarray(sim.unwrapped.cue_goal, float) - ([ControlConfig().near_offset, 0.0]
                                                           if relation == "near" else [0.0, 0.0])
    return bool(np.linalg.norm(landing - target) < RULE[relation])


def main() -> None:
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="what", required=True)
    c = sub.add_parser("chance")
    c.add_argument("--seeds", type=seed_range, default=seed_range("20000-20099"))
    p = sub.add_parser("perception")
    p.add_argument("--task", required=True, choices=sorted(TASKS))
    p.add_argument("--policy", required=True)
    p.add_argument("--arm", required=True, help='as the report names it, e.g. "base" or "PCD α=1 second"')
    p.add_argument("--seeds", type=seed_range, default=seed_range("20000-20039"))
    p.add_argument("--store", default=str(ROOT / "results" / "positive_control.sqlite"))
    args = ap.parse_args()
    from workers.runtime import ensure_render_env, set_threads

    ensure_render_env()
    set_threads(1)
    if args.what == "chance":
        chance(args.seeds)
    else:
        perception(args.task, args.policy, args.arm, args.seeds, args.store)


if __name__ == "__main__":
    main()
