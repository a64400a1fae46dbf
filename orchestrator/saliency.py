"""`pcd saliency STORE`: saliency maps for the saved episodes of a store (post hoc: the sweep itself
is not slowed down). For every finished trial with frames (sweep ``save_frames: true``) it writes
``<trial>.saliency.npz`` (maps per step, original and masked frames) and ``<trial>.saliency.json``
(the share of saliency mass inside the ground-truth task objects, per step and averaged) beside the
frames; the report and the dashboard's episode viewer pick them up. Resumable: done trials are skipped.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from orchestrator.store import ResultStore
from workers.diagnostics.saliency import episode_saliency
from workers.policies import checkpoint_family, load_policy


def sidecar(artifacts: Path, trial_id: str) -> Path:
    return artifacts / f"{trial_id}.saliency.json"


def _policy_paths(store: ResultStore) -> dict[str, str]:
    """Policy name -> checkpoint, from the sweeps' recorded configs."""
    out = {}
    for sweep in store.sweeps():
        for name, ckpt in sweep["config"].get("policies", {}).items():
            out[name] = ckpt
    return out


def compute(store_path: str | Path, limit: int | None = None, camera: str = "base_camera", out=print) -> int:

    store_path = Path(store_path)
    artifacts = store_path.with_suffix(".artifacts")
    store = ResultStore(store_path, readonly=True)
    try:
        paths = _policy_paths(store)
        results = store.results()
    finally:
        store.close()
    policies: dict[str, object] = {}
    done = 0
    for spec, _ in results:
        frames_path = artifacts / f"{spec.trial_id}.npz"
        if not frames_path.is_file() or sidecar(artifacts, spec.trial_id).is_file():
            continue
        if limit is not None and done >= limit:
            break
        if spec.policy not in paths:
            out(f"  {spec.trial_id}: no checkpoint recorded for policy {spec.policy!r}; skipped")
            continue
        ckpt = paths[spec.policy]
        if ckpt not in policies:
            policies[ckpt] = load_policy(checkpoint_family(ckpt), ckpt)
        with np.load(frames_path, allow_pickle=False) as f:
            frames = {k: f[k] for k in f.files}
        if "action" not in frames:
            out(f"  {spec.trial_id}: frames from an older version (no actions saved); skipped")
            continue
        res = episode_saliency(policies[ckpt], frames, str(frames["instruction"]), spec.seed, camera)
        maps = {f"{camera}/{k}": v.astype(np.float16) for k, v in res["maps"].items()}
        tmp = artifacts / f"{spec.trial_id}.saliency.tmp.npz"
        np.savez_compressed(tmp, **maps)
        os.replace(tmp, artifacts / f"{spec.trial_id}.saliency.npz")
        summary = {"camera": camera, "per_step": res["mass_in_objects"],
                   "mass_in_objects": {k: float(np.nanmean(v)) for k, v in res["mass_in_objects"].items()}}
        sidecar(artifacts, spec.trial_id).write_text(json.dumps(summary))
        done += 1
        out(f"  {spec.trial_id} ({spec.policy}, {spec.method}): saliency mass in task objects "
            + ", ".join(f"{k} {v:.2f}" for k, v in summary["mass_in_objects"].items()))
    return done
