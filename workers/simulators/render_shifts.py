"""Render the first frame of one seed under every shift (docs/shifts/*.png and a labelled grid)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from workers.simulators.scenes import SHIFTS


def render_shifts(task: str, out_dir: str | Path, seed: int = 0, size: int = 256) -> Path:
    from workers.simulators.maniskill import ManiSkillSimulator

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tiles = []
    for shift in SHIFTS.names():
        sim = ManiSkillSimulator(task, shift=shift)
        frame = sim.reset(seed).images["base_camera"]
        sim.close()
        big = cv2.resize(frame, (size, size), interpolation=cv2.INTER_NEAREST)[..., ::-1].copy()
        cv2.imwrite(str(out / f"{task}_{shift}.png"), big)
        cv2.putText(big, shift, (6, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2, cv2.LINE_AA)
        tiles.append(big)
    while len(tiles) % 5:
        tiles.append(np.zeros_like(tiles[0]))
    grid = np.vstack([np.hstack(tiles[i:i + 5]) for i in range(0, len(tiles), 5)])
    path = out / f"{task}_shifts.png"
    cv2.imwrite(str(path), grid)
    return path
