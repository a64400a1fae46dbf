"""Pictures with and without the BRDF-table substitute (workers/simulators/brdf_lut.py) must be identical.

Runs the same episodes (seeded random actions) in two fresh processes, one with SAPIEN's own table
(``PCD_BRDF_LUT=sapien``) and one with the substitute, and compares every camera's RGB and segmentation
frame by frame (SHA-256 of each array), for each task x shift given. Also prints what the first picture
of a process cost on each side.

    python scripts/brdf_lut_parity.py                       # every task, every scene shift of move_near
    python scripts/brdf_lut_parity.py --cases pick_cube:train move_near:dim --steps 10
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def default_cases() -> list[str]:
    from workers.simulators.scenes import SHIFTS
    from workers.simulators.tasks import load_tasks

    tasks = load_tasks()
    cases = [f"{name}:train" for name in tasks.names() if not name.startswith("bridge_")]
    return cases + [f"move_near:{shift}" for shift in SHIFTS.names() if shift != "train"]


def record(cases: list[str], steps: int) -> dict:
    """One process: for each case, the hashes of every frame of one short episode."""
    import numpy as np

    from workers.simulators.maniskill import ManiSkillSimulator

    out: dict = {"cases": {}}
    for case in cases:
        task, shift = case.split(":")
        t0 = time.perf_counter()
        sim = ManiSkillSimulator(task, shift=shift)
        out.setdefault("first_build_s", time.perf_counter() - t0)
        rng = np.random.default_rng(0)
        obs, hashes = sim.reset(seed=3), []
        for _ in range(steps + 1):
            for cam in sorted(obs.images):
                hashes.append(hashlib.sha256(obs.images[cam].tobytes() + obs.segmentation[cam].tobytes()).hexdigest())
            obs, _, _ = sim.step(rng.uniform(-1, 1, size=sim.unwrapped.action_space.shape[-1]))
        sim.close()
        out["cases"][case] = hashes
    return out


def run_side(mode: str, cases: list[str], steps: int) -> dict:
    env = {**os.environ, "PCD_BRDF_LUT": mode}
    proc = subprocess.run([sys.executable, __file__, "--record", "--steps", str(steps), "--cases", *cases],
                          env=env, capture_output=True, text=True, cwd=ROOT, timeout=3600)
    if proc.returncode != 0:
        raise SystemExit(f"{mode} side failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", nargs="*", help="task:shift pairs (default: every task, every shift of move_near)")
    ap.add_argument("--steps", type=int, default=15)
    ap.add_argument("--record", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    from workers.runtime import ensure_render_env, set_threads

    ensure_render_env()
    set_threads(1)
    cases = args.cases or default_cases()
    if args.record:
        print(json.dumps(record(cases, args.steps)))
        return 0
    sides = {mode: run_side(mode, cases, args.steps) for mode in ("sapien", "substitute")}
    differ = [c for c in cases if sides["sapien"]["cases"][c] != sides["substitute"]["cases"][c]]
    frames = sum(len(h) for h in sides["sapien"]["cases"].values())
    print(f"{len(cases)} task/shift cases, {frames} frames (RGB + segmentation) each side: "
          f"{frames - sum(len(sides['sapien']['cases'][c]) for c in differ)} identical; "
          f"cases that differ: {differ or 'none'}")
    print(f"first env build of a process: SAPIEN's table {sides['sapien']['first_build_s']:.1f} s, "
          f"substitute {sides['substitute']['first_build_s']:.1f} s")
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
