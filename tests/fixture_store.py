"""A small results store with known numbers, built by hand (no simulator): the report and the
dashboard tests check their tables and charts against these counts."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from orchestrator.spec import TrialSpec
from orchestrator.store import ResultStore

# base succeeds on seeds 0-5 of 10; PCD alpha 0.5 on seeds 0-7; PCD alpha 1.0 on seeds 2-9.
SUCCESS = {("base", 0.0): set(range(6)), ("pcd", 0.5): set(range(8)), ("pcd", 1.0): set(range(2, 10))}
EVIL_POLICY = '<img src=x onerror="window.PWNED=1">'


def spec(method: str, alpha: float, seed: int, policy: str = "toy_policy") -> TrialSpec:
    masked = method != "base"
    return TrialSpec(task="pick_cube", policy=policy, family="ar", policy_sha="0" * 16, method=method, alpha=alpha,
                     annotator="gt" if masked else None, tracker="gt" if masked else None,
                     inpainter="telea" if masked else None, beta=0.0, strategy="all" if masked else None,
                     decoder_preset="default", cfg_weight=1.5, cfg_start=0, num_samples=0, shift="train",
                     episode=seed, seed=seed)


def result(success: bool, steps: int = 10) -> dict:
    return {"success_any": success, "success_final": success, "first_success_step": 3 if success else None,
            "steps": steps, "mask_failures": 1, "changed_dims": 0, "policy_rss_mb": 512.0,
            "timings_ms": {"policy_ms": 4.0, "mask_ms": 1.0, "env_ms": 30.0, "reset_ms": 20.0}}


def reliance_checks() -> list[dict]:
    """Two object-reliance results from known synthetic actions: one policy follows the object (0.8)
    and the cue (0.3), and PCD raises the object weight; the other follows the cue only (flagged)."""
    from workers.diagnostics.reliance import summarize

    rng = np.random.default_rng(1)
    obj, cue = rng.uniform(-1, 1, (40, 2)), rng.uniform(-1, 1, (40, 2))
    noise = lambda: 0.02 * rng.normal(size=(40, 2))  # noqa: E731
    both = {"original": 0.8 * obj + 0.3 * cue + noise(), "masked": 0.1 * obj + 0.3 * cue + noise(),
            "pcd_1": 1.2 * obj + 0.1 * cue + noise()}
    cue_only = {k: 0.5 * cue + noise() for k in ("original", "masked", "pcd_1")}
    out = []
    for name, actions, div in (("follows_both", both, 0.2), (EVIL_POLICY, cue_only, 0.001)):
        r = summarize(actions, obj, cue, np.full(40, div), n_boot=200)
        r.update(task="move_near", shift="cue_broken", policy=name, family="diffusion", seed_base=0, alphas=[1.0])
        out.append(r)
    return out


def build(path: Path, evil: bool = False, shift_study: bool = False) -> dict:
    """Writes the store (and one trial's frames); returns {"frames_trial": id, "specs": {...}}.
    ``shift_study`` adds a study whose x is the scene (the base on two scenes)."""
    store = ResultStore(path)
    specs = {(m, a, s): spec(m, a, s) for (m, a) in SUCCESS for s in range(10)}
    store.register("toy_alpha", list(specs.values()))
    store.record_sweep("toy_alpha", "alpha", json.dumps({"name": "toy_alpha"}), [s.trial_id for s in specs.values()])
    for (m, a, s), sp in specs.items():
        store.finish(sp.trial_id, result(s in SUCCESS[m, a]))
    if evil:  # a policy name that is HTML: the dashboard must show it as text
        bad = [spec("base", 0.0, s, EVIL_POLICY) for s in range(2)]
        store.register("toy_evil", bad)
        store.record_sweep("toy_evil", "main", json.dumps({"name": "toy_evil"}), [b.trial_id for b in bad])
        for b in bad:
            store.finish(b.trial_id, result(True))
    if shift_study:
        shifted = [replace(spec("base", 0.0, s), shift=shift) for shift in ("train", "cue_broken") for s in range(2)]
        store.register("toy_shifts", shifted)
        store.record_sweep("toy_shifts", "shifts", json.dumps({"name": "toy_shifts"}), [b.trial_id for b in shifted])
        for b in shifted:
            store.finish(b.trial_id, result(b.episode == 0))
    for i, r in enumerate(reliance_checks()):
        store.put_diagnostic(f"object_reliance|toy|{i}", "object_reliance", r)
    pending = spec("pcd", 2.0, 0)
    store.register("toy_alpha", [pending])  # one trial still to run: progress shows it
    store.record_sweep("toy_alpha", "alpha", json.dumps({"name": "toy_alpha"}),
                       [s.trial_id for s in specs.values()] + [pending.trial_id])
    store.close()
    frames_trial = specs["pcd", 1.0, 3].trial_id
    art = path.with_suffix(".artifacts")
    art.mkdir(exist_ok=True)
    rng = np.random.default_rng(0)
    original = rng.integers(0, 255, (4, 32, 32, 3), dtype=np.uint8)
    mask = np.zeros((4, 32, 32), bool)
    mask[:, 8:16, 8:16] = True
    actions = rng.normal(size=(4, 7)).astype(np.float32)
    np.savez_compressed(art / f"{frames_trial}.npz", **{"base_camera/original": original, "base_camera/mask": mask,
                                                         "base_camera/masked": original[:, ::-1],
                                                         "action": actions + 0.5})
    # its paired base episode (seed 3): the side-by-side view shows both
    np.savez_compressed(art / f"{specs['base', 0.0, 3].trial_id}.npz",
                        **{"base_camera/original": original[:, :, ::-1], "action": actions})
    sal = rng.random((4, 32, 32)).astype(np.float16)
    np.savez_compressed(art / f"{frames_trial}.saliency.npz", **{"base_camera/original": sal})
    (art / f"{frames_trial}.saliency.json").write_text(json.dumps({"mass_in_objects": {"original": 0.25}}))
    return {"frames_trial": frames_trial, "base_trial": specs["base", 0.0, 3].trial_id, "specs": specs}
