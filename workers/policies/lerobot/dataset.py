"""`pcd record` demonstrations as a LeRobotDataset, written by lerobot's own writer. Runs in the LeRobot venv:

    .venv-lerobot/bin/python -m workers.policies.lerobot.dataset DEMOS OUT [--image-size 96] [--fps 10]
    pcd export-lerobot DEMOS OUT ...          # the same, from this project's venv

Each demonstration (one ``episode_*.npz``, workers/simulators/recorder.py) becomes one episode:

| LeRobot feature | from the demo | dtype, shape |
| --- | --- | --- |
| ``observation.images.<camera>`` | ``images`` (the policy view), ``images_<camera>`` (others) | image [S, S, 3] |
| ``observation.state`` | ``proprio``: TCP xyz, gripper width, t / max_steps | float32 [5] |
| ``action`` | ``actions``: the expert's clean action (the label) | float32 [7] |
| ``task`` | ``instruction`` | string |

Frames are area-resized to ``--image-size`` and stored as images (``use_videos=False``: nothing is lost to a
video codec, and nothing needs ffmpeg's encoders). ``lerobot-train --dataset.repo_id=local/NAME
--dataset.root=OUT`` trains on it. The timestamps are ``frame_index / fps``, and training reads its windows by
them, so for simulator demonstrations any one rate works (``--fps``, default 10).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np
from lerobot.datasets.lerobot_dataset import LeRobotDataset

STATE_NAMES = ["tcp_x", "tcp_y", "tcp_z", "gripper_width", "progress"]
ACTION_NAMES = ["dx", "dy", "dz", "drx", "dry", "drz", "gripper"]


def demo_files(demos: str | Path) -> list[Path]:
    files = sorted(Path(demos).glob("episode_*.npz"))
    if not files:
        raise FileNotFoundError(f"no demonstrations (episode_*.npz) in {demos}: `pcd record` writes them")
    return files


def views(demo, camera: str | None = None) -> dict[str, str]:
    """LeRobot image feature -> the demo's key: the policy view (``images``, named by the demo's ``camera``, or
    ``camera`` for a demo recorded before that field), then each further view."""
    camera = camera or (str(demo["camera"]) if "camera" in demo.files else None)
    if camera is None:
        raise ValueError("these demonstrations do not name their policy view (recorded before the 'camera' field): "
                         "give it with --camera (base_camera on the tabletop tasks, 3rd_view_camera on Bridge)")
    out = {f"observation.images.{camera}": "images"}
    out.update({f"observation.images.{k.removeprefix('images_')}": k for k in demo.files if k.startswith("images_")})
    return out


def export(demos: str | Path, out: str | Path, repo_id: str, image_size: int = 96, fps: int = 10,
           limit: int | None = None, camera: str | None = None) -> LeRobotDataset:
    files = demo_files(demos)[:limit]
    with np.load(files[0]) as first:
        keys = views(first, camera)
        state_dim, action_dim = first["proprio"].shape[1], first["actions"].shape[1]
    features = {k: {"dtype": "image", "shape": (image_size, image_size, 3), "names": ["height", "width", "channels"]}
                for k in keys}
    features["observation.state"] = {"dtype": "float32", "shape": (state_dim,), "names": STATE_NAMES[:state_dim]}
    features["action"] = {"dtype": "float32", "shape": (action_dim,), "names": ACTION_NAMES[:action_dim]}
    dataset = LeRobotDataset.create(repo_id, fps, features, root=out, use_videos=False)
    for path in files:
        with np.load(path) as demo:
            instruction = str(demo["instruction"])
            frames = {k: [_resized(im, image_size) for im in demo[v]] for k, v in keys.items()}
            for t in range(len(demo["actions"])):
                frame = {k: frames[k][t] for k in keys}
                frame.update({"observation.state": demo["proprio"][t].astype(np.float32),
                              "action": demo["actions"][t].astype(np.float32), "task": instruction})
                dataset.add_frame(frame)
        dataset.save_episode()
    dataset.finalize()
    return dataset


def _resized(image: np.ndarray, size: int) -> np.ndarray:
    if image.shape[:2] == (size, size):
        return image
    return cv2.resize(image, (size, size), interpolation=cv2.INTER_AREA)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="pcd export-lerobot", description=__doc__.split("\n")[0])
    parser.add_argument("demos", help="a folder of `pcd record` demonstrations (episode_*.npz)")
    parser.add_argument("out", help="the LeRobotDataset's folder (must not exist)")
    parser.add_argument("--repo-id", default=None, help="the dataset's repo id (default: local/<out's name>)")
    parser.add_argument("--image-size", type=int, default=96, help="frames are area-resized to this (default 96)")
    parser.add_argument("--fps", type=int, default=10)
    parser.add_argument("--limit", type=int, default=None, help="the first N demonstrations only")
    parser.add_argument("--camera", default=None, help="the policy view's name (default: the one the demos name)")
    args = parser.parse_args(argv)
    if Path(args.out).exists():
        parser.error(f"{args.out} exists: a LeRobotDataset is written into a new folder")
    try:
        dataset = export(args.demos, args.out, args.repo_id or f"local/{Path(args.out).name}", args.image_size,
                         args.fps, args.limit, args.camera)
    except (FileNotFoundError, ValueError) as err:
        print(f"pcd export-lerobot: error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {dataset.meta.total_episodes} episodes, {dataset.meta.total_frames} frames to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
