"""Mask quality (IoU against the simulator's GT mask) per annotator x tracker over expert episodes
of every offline task, and ms per frame per stage. SAM2 / Grounding DINO / LaMa need a user's
weights and are skipped unless given (--sam2-checkpoint, ...).

Usage: python benchmarks/mask_quality.py [--seeds 2] [--size 128]
"""

from __future__ import annotations

import argparse
import itertools
import statistics
from collections import defaultdict

import numpy as np

from workers.runtime import ensure_render_env, set_threads


def episode_frames(task: str, seed: int, size: int):
    from workers.simulators.maniskill import ManiSkillSimulator

    sim = ManiSkillSimulator(task, image_size=size)
    obs = sim.reset(seed)
    act, frames = sim.expert(), [obs]
    for t in range(sim.max_steps - 1):
        obs, _, _ = sim.step(act(obs, t))
        frames.append(obs)
    instruction, objects = sim.instruction, sim.task_objects
    sim.close()
    return frames, instruction, objects


def iou(a: np.ndarray, b: np.ndarray) -> float | None:
    union = (a | b).sum()
    return None if union == 0 else float((a & b).sum() / union)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--tasks", nargs="*")
    ap.add_argument("--sam2-checkpoint")
    args = ap.parse_args()
    ensure_render_env()
    set_threads(1)
    from workers.maskers import Track2Mask, Track2MaskConfig
    from workers.simulators.tasks import offline_tasks

    annotators = ["gt", "point", "box", "color_detector"]
    trackers = ["gt", "opencv"] + (["sam2"] if args.sam2_checkpoint else [])
    ious, times = defaultdict(list), defaultdict(lambda: defaultdict(list))
    for task in args.tasks or offline_tasks():
        for seed in range(args.seeds):
            frames, instruction, objects = episode_frames(task, 1000 + seed, args.size)
            cam = next(iter(frames[0].images))
            for ann, trk in itertools.product(annotators, trackers):
                opts = {"checkpoint": args.sam2_checkpoint} if trk == "sam2" else {}
                masker = Track2Mask(Track2MaskConfig(annotator=ann, tracker=trk, dilation=0, seed=seed,
                                                     tracker_options=opts))
                masker.reset(frames[0], instruction, objects)
                for f in frames:
                    res = masker.mask(f)
                    gt = np.isin(f.segmentation[cam], [i for o in objects for i in f.object_ids[o]])
                    gt &= ~np.isin(f.segmentation[cam], f.robot_ids)
                    v = iou(res.masks[cam], gt)
                    if v is not None:
                        ious[task, ann, trk].append(v)
                    for stage, ms in res.timings.items():
                        if stage != "annotate_ms":
                            times[ann, trk][stage].append(ms)
                    times[ann, trk]["annotate_ms"].append(masker.reset_ms)
    print(f"mean IoU vs GT (dilation 0), {args.seeds} expert episodes per task, {args.size}px")
    print("| task | " + " | ".join(f"{a}+{t}" for a, t in itertools.product(annotators, trackers)) + " |")
    print("|---" * (1 + len(annotators) * len(trackers)) + "|")
    for task in args.tasks or offline_tasks():
        cells = [f"{statistics.mean(ious[task, a, t]):.2f}" for a, t in itertools.product(annotators, trackers)]
        print(f"| {task} | " + " | ".join(cells) + " |")
    print(f"\nms per frame per stage (median), {args.size}px")
    print("| annotator+tracker | annotate (frame 0) | track | post | inpaint (telea) |\n|---|---|---|---|---|")
    for (a, t), st in times.items():
        print(f"| {a}+{t} | {statistics.median(st['annotate_ms']):.2f} | {statistics.median(st['track_ms']):.2f} | "
              f"{statistics.median(st['post_ms']):.2f} | {statistics.median(st['inpaint_ms']):.2f} |")


if __name__ == "__main__":
    main()
