"""Render the first frame of one seed under every shift (docs/shifts/*.png and a labelled grid)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from workers.simulators.bridge_scenes import BRIDGE_SHIFTS
from workers.simulators.maniskill import ManiSkillSimulator
from workers.simulators.scenes import SHIFTS
from workers.simulators.tasks import load_tasks


def render_shifts(task: str, out_dir: str | Path, seed: int = 0, size: int = 256) -> Path:
    """Every shift the task takes (the tabletop ones, or SIMPLER's Bridge ones at their own 640x480 camera,
    saved at ``size`` px wide)."""

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tiles = []
    kind = load_tasks().get(task).shifts
    for shift in BRIDGE_SHIFTS if kind == "bridge" else SHIFTS.names():
        sim = ManiSkillSimulator(task, shift=shift)
        frame = sim.reset(seed).images[sim.task.camera]
        sim.close()
        height = round(size * frame.shape[0] / frame.shape[1])
        big = cv2.resize(frame, (size, height), interpolation=cv2.INTER_AREA)[..., ::-1].copy()
        cv2.imwrite(str(out / f"{task}_{shift}.png"), big)
        cv2.putText(big, shift, (6, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2, cv2.LINE_AA)
        tiles.append(big)
    while len(tiles) % 5:
        tiles.append(np.zeros_like(tiles[0]))
    grid = np.vstack([np.hstack(tiles[i:i + 5]) for i in range(0, len(tiles), 5)])
    path = out / f"{task}_shifts.png"
    cv2.imwrite(str(path), grid)
    return path
