"""One frame of each of SIMPLER's Google-robot scenes beside the real photo it is matched to (docs/google/*.png).

Each image: the policy's view (the render with the photo behind it) | the render alone | the photo. Needs the
Google-robot assets: MS_ASSET_DIR=<folder> python scripts/render_google_frames.py [--out docs/google]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from workers.runtime import ensure_render_env

SCENES = {"PCDGooglePickCokeCan-v1": 0, "PCDGoogleMoveNear-v1": 13, "PCDGoogleOpenDrawer-v1": 0,
          "PCDGoogleCloseDrawer-v1": 0, "PCDGoogleAppleDrawer-v1": 4}  # env id -> the episode shown


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/google")
    ap.add_argument("--width", type=int, default=320)
    args = ap.parse_args()
    ensure_render_env(reexec=False)
    import gymnasium as gym
    import mani_skill.envs  # noqa: F401  (after the render env)

    from workers.simulators import brdf_lut, google_robot, google_scenes  # noqa: F401  (registers the scenes)

    brdf_lut.install()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for env_id, episode in SCENES.items():
        env = gym.make(env_id, obs_mode="rgb+segmentation", render_mode="rgb_array", sim_backend="cpu",
                       render_backend="cpu", control_mode=google_robot.CONTROL_MODE, num_envs=1)
        u = env.unwrapped
        obs, _ = env.reset(seed=0, options={"episode_id": episode})
        seen = obs["sensor_data"]["overhead_camera"]["rgb"][0].numpy()
        photo = u._rgb_overlay_images["overhead_camera"].numpy()
        u.rgb_overlay_mode = "none"
        alone = u.get_obs()["sensor_data"]["overhead_camera"]["rgb"][0].numpy()
        env.close()
        height = round(args.width * seen.shape[0] / seen.shape[1])
        tiles = []
        for image, label in ((seen, "policy's view"), (alone, "render"), (photo, "real photo")):
            tile = cv2.resize(np.ascontiguousarray(image), (args.width, height), interpolation=cv2.INTER_AREA)
            tile = tile[..., ::-1].copy()
            cv2.putText(tile, label, (6, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 2, cv2.LINE_AA)
            tiles.append(tile)
        path = out / f"{env_id.removeprefix('PCDGoogle').removesuffix('-v1').lower()}.png"
        cv2.imwrite(str(path), np.hstack(tiles))
        print(path)


if __name__ == "__main__":
    main()
