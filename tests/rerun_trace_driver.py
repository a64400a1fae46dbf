"""Runs trials in this (fresh) process and prints, per trial and step, digests of everything that decides it:
the observation (image, proprio), the mask and masked image, the decoder's pick and its base pick, and the
action. tests/test_reproducible.py compares two such runs bit for bit.

    python tests/rerun_trace_driver.py TASK FAMILY CHECKPOINT SEEDS [--no-pcm] [--method pcd]
"""

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def digest(x) -> str:
    return hashlib.sha1(np.ascontiguousarray(x).tobytes()).hexdigest()[:12]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("task")
    ap.add_argument("family")
    ap.add_argument("checkpoint")
    ap.add_argument("seeds", help="comma-separated, run in this order in one env")
    ap.add_argument("--no-pcm", action="store_true")
    ap.add_argument("--method", default="pcd", choices=("base", "pcd"))
    args = ap.parse_args()
    from workers.maskers.track2mask import build_track2mask
    from workers.pcd.build import agent_for, build_decoder
    from workers.policies import load_policy
    from workers.rollout import EpisodeSpec, rollout
    from workers.runtime import set_threads
    from workers.simulators.maniskill import ManiSkillSimulator

    set_threads(1)
    sim = ManiSkillSimulator(args.task, persistent_contacts=not args.no_pcm)
    agent = agent_for(load_policy(args.family, args.checkpoint))
    decided: list = []
    act = agent.act

    def logged(obs, masked, instruction, decoder):
        action, info = act(obs, masked, instruction, decoder)
        decided.append((digest(obs.proprio), digest(action), digest(info.get("base_action", action))))
        return action, info

    agent.act = logged
    out = {}
    for seed in (int(s) for s in args.seeds.split(",")):
        decided.clear()
        pcd = args.method == "pcd"
        masker = build_track2mask(annotator="gt", tracker="gt", inpainter="telea", seed=seed) if pcd else None
        res = rollout(sim, agent, masker, EpisodeSpec(seed=seed, decoder=build_decoder(args.family, 1.0 if pcd else 0.0,
                                                                                     seed=seed),
                                                      use_masker=pcd, keep_frames=True))
        frames = res.frames[sim.task.camera]
        steps = [{"image": digest(frames["original"][t]), "decision": list(decided[t]),
                  **({"mask": digest(frames["mask"][t]), "masked": digest(frames["masked"][t])} if pcd else {})}
                 for t in range(res.steps)]
        out[seed] = {"success_any": res.success_any, "changed_dims": res.changed_dims, "steps": steps}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
