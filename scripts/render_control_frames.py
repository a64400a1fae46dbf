"""Render the positive control's test frames (#26): tests/data/control_frames.npz.

For move_near on cue-broken scenes, the scripted expert runs each seed to the first carry step (t = 27:
the cube lifted, the place still ahead); the first frame (the masker's annotation frame) and that step's
frame are kept, with segmentation, object ids and proprioception, for the first ``--frames`` seeds where
the control policy sees all three (cube, target, marker) and its object- and cue-implied actions differ
by more than 0.3 in x or y. The fast test then needs no renderer.

    python scripts/render_control_frames.py [--frames 10]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

OUT = ROOT / "tests" / "data" / "control_frames.npz"
CARRY_STEP = 27


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=10)
    args = ap.parse_args()
    from workers.policies.control import ControlConfig, ControlTokenPolicy
    from workers.runtime import ensure_render_env, set_threads

    ensure_render_env()
    set_threads(1)
    from workers.simulators.maniskill import ManiSkillSimulator

    sim = ManiSkillSimulator("move_near", shift="cue_broken")
    policy = ControlTokenPolicy(ControlConfig(pi_cue=0.6))
    arrays, kept, seed = {}, 0, 0
    while kept < args.frames:
        first = obs = sim.reset(seed=seed)
        expert = sim.expert()
        for t in range(CARRY_STEP):
            obs, _, _ = sim.step(expert(obs, t))
        (_, a_o), (_, a_c) = policy.beliefs(obs, sim.instruction)
        if a_o is not None and a_c is not None and np.abs(a_o[:2] - a_c[:2]).max() > 0.3:
            for tag, o in (("first", first), ("carry", obs)):
                arrays[f"{kept}/{tag}/image"] = o.images["base_camera"]
                arrays[f"{kept}/{tag}/segmentation"] = o.segmentation["base_camera"].astype(np.int16)  # ids are small
                arrays[f"{kept}/{tag}/proprio"] = o.proprio
                arrays[f"{kept}/{tag}/step"] = np.int64(o.step)
            arrays[f"{kept}/seed"] = np.int64(seed)
            kept += 1
        seed += 1
    arrays["object_ids"] = np.array([f"{k}:{','.join(map(str, v))}" for k, v in obs.object_ids.items()])
    arrays["robot_ids"] = np.array(obs.robot_ids, dtype=np.int64)
    arrays["instruction"] = np.array(sim.instruction)
    arrays["task_objects"] = np.array(sim.task_objects)
    sim.close()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT, **arrays)
    print(f"{OUT.relative_to(ROOT)}: {kept} frames from seeds 0-{seed - 1} ({OUT.stat().st_size / 1e3:.0f} KB)")


if __name__ == "__main__":
    main()
