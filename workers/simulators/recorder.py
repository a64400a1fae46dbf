"""Record scripted-expert demonstrations, one compressed .npz per successful episode.

**Format** (numpy's own ``.npz``: readable with numpy alone, zip-compressed, and one file per
episode, so parallel recorders need no shared writer and a rename makes each file appear whole):

| key | dtype, shape | what |
| --- | --- | --- |
| images | uint8 [T, H, W, 3] | the policy camera's RGB |
| camera | str | that camera's name (demos recorded before it existed lack it) |
| images_<camera> | uint8 [T, H, W, 3] | each further view's RGB (multi-view tasks, e.g. images_hand_camera) |
| masks_<camera> | bool [T, K, H, W] | that view's ground-truth masks |
| masks | bool [T, K, H, W] | ground-truth mask of each task object (``mask_names`` order) |
| mask_names | str [K] | task-object nouns, as in the instruction |
| proprio | float32 [T, 5] | TCP xyz, gripper width, t / max_steps |
| actions | float32 [T, 7] | the expert's clean action (label) |
| seed | int64 | the reset seed |
| instruction | str | the language instruction |
| task, shift | str | task name, scene shift name |
| scene | str | the SceneConfig as JSON (every scene factor) |

Episodes run the full horizon (the policy must also learn to hold on after success, or final-step
success means nothing). Resumable: an episode whose file exists is skipped, and files appear atomically (write, then
rename), so a killed recorder never leaves a half-written demo. Executed actions get a little
Gaussian noise (DART-style) while the *label* stays the expert's clean action, so the data shows
how to recover from small errors.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from workers.simulators.maniskill import ManiSkillSimulator

DEMO_SEED_OFFSET = 100_000  # demo seeds never overlap evaluation seeds (0 .. 99_999)


@dataclass(frozen=True)
class RecordConfig:
    task: str
    out_dir: str
    episodes: int
    noise: float = 0.1
    image_size: int = 128
    shift: str = "train"


def episode_path(out_dir: str | Path, index: int) -> Path:
    return Path(out_dir) / f"episode_{index:06d}.npz"


def _policy_frames(sim, image: np.ndarray, masks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A frame and its masks as the policy sees them: resized to ``sim.policy_size`` where the scene renders
    larger (SIMPLER's 640x480; area interpolation for the image, nearest for the masks)."""
    size = getattr(sim, "policy_size", None)
    if size is None:
        return image, masks
    import cv2  # lazy: OpenCV only where images are resized or drawn

    small = cv2.resize(image, (size, size), interpolation=cv2.INTER_AREA)
    return small, np.stack([cv2.resize(m.astype(np.uint8), (size, size), interpolation=cv2.INTER_NEAREST) > 0
                            for m in masks])


def record_episode(sim, seed: int, noise: float) -> dict[str, np.ndarray] | None:
    """``noise``: the executed action's Gaussian noise, as a share of the task's per-step translation
    (``TaskInfo.action_scale``: 1 on the normalised tabletop controllers, metres on SIMPLER's)."""
    rng = np.random.default_rng(seed)
    obs = sim.reset(seed)
    act = sim.expert()
    frames, proprio, actions, masks = [], [], [], []
    extra = {c: ([], []) for c in sim.task.extra_cameras}
    cam = sim.task.camera
    nouns = list(sim.task_objects)
    scale = sim.task.action_scale
    for t in range(sim.max_steps):
        label = act(obs, t)
        image, mask = _policy_frames(sim, obs.images[cam],
                                     np.stack([np.isin(obs.segmentation[cam], obs.object_ids[n]) for n in nouns]))
        frames.append(image)
        masks.append(mask)
        for c, (imgs, ms) in extra.items():
            image, mask = _policy_frames(sim, obs.images[c],
                                         np.stack([np.isin(obs.segmentation[c], obs.object_ids[n]) for n in nouns]))
            imgs.append(image)
            ms.append(mask)
        proprio.append(obs.proprio)
        actions.append(label)
        executed = label.copy()
        executed[:3] = np.clip(executed[:3] + rng.normal(0, noise * scale, 3), -scale, scale)
        obs, success, done = sim.step(executed)
        if done:  # demos run the full horizon: the expert keeps holding the cube after success
            break
    if not success:  # kept only if the task is still solved at the last step
        return None
    views = {f"{kind}_{c}": np.stack(v) for c, (imgs, ms) in extra.items() for kind, v in (("images", imgs),
                                                                                           ("masks", ms))}
    return dict(images=np.stack(frames), camera=np.str_(cam), masks=np.stack(masks), mask_names=np.array(nouns),
                **views,
                proprio=np.stack(proprio), actions=np.stack(actions), seed=np.int64(seed),
                instruction=np.str_(sim.instruction), task=np.str_(sim.task.name), shift=np.str_(sim.shift),
                scene=np.str_(scene_json(sim)))


def scene_json(sim) -> str:

    scene = getattr(sim.unwrapped, "scene_config", None)
    return json.dumps(asdict(scene) if scene is not None else {"shift": "none (fixed scene)"}, sort_keys=True)


def record(cfg: RecordConfig, worker: int = 0, num_workers: int = 1) -> tuple[int, int]:
    """Record episodes ``worker, worker + num_workers, ...``; returns (recorded, failed)."""


    out = Path(cfg.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    todo = [i for i in range(worker, cfg.episodes, num_workers) if not episode_path(out, i).exists()]
    if not todo:
        return 0, 0
    sim = ManiSkillSimulator(cfg.task, image_size=cfg.image_size, shift=cfg.shift)
    recorded = failed = 0
    try:
        for i in tqdm(todo, desc=f"record {cfg.task} [{worker}]", position=worker, mininterval=2.0):
            demo = record_episode(sim, DEMO_SEED_OFFSET + i, cfg.noise)
            if demo is None:
                failed += 1
                continue
            tmp = episode_path(out, i).with_suffix(".tmp.npz")
            np.savez_compressed(tmp, **demo)
            os.replace(tmp, episode_path(out, i))
            recorded += 1
    finally:
        sim.close()
    return recorded, failed
