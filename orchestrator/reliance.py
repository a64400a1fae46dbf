"""`pcd reliance CONFIG`: the object-reliance pre-study check (``workers/diagnostics/reliance.py``) for every
task x policy of a sweep config, written into the config's results store, where `pcd report` and the
dashboard show it beside the studies (orchestrator/report/reliance_tables.py).

Each (task, scene, policy, weights, seeds, alphas) result is stored under one key; a key already in
the store is skipped, so the command resumes. The probe frames of a task are collected once and
shared by every policy (paired across policies).
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from orchestrator.config import is_remote, load_config
from orchestrator.grid import weights_sha
from orchestrator.report.reliance_tables import KIND, probe_label
from orchestrator.store import ResultStore
from workers.diagnostics.reliance import (
    CARRY_STEP,
    carry_label,
    check_carry_step,
    check_control,
    collect_probes,
    diagnose,
    probe_for,
)
from workers.policies import checkpoint_family, load_policy
from workers.runtime import ensure_render_env, set_threads
from workers.simulators.scenes import SHIFTS, load_shift_file
from workers.simulators.tasks.cards import CARDS


def result_key(task: str, shift: str, policy: str, sha: str, seeds: int, seed_base: int, alphas,
               carry_step=CARRY_STEP, control: str = "none") -> str:
    """The defaults (carry frame 27, no control) add nothing to the key, so results stored before they
    were choices keep theirs; tasks probed at step 0 (pick_cube: reach) never add the frame. Several
    frames (pooled): ``|carry27-30``."""
    label = carry_label(carry_step)
    frame = f"|carry{label}" if CARDS[task].shifts == "tabletop" and label != str(CARRY_STEP) else ""
    extra = "" if control == "none" else f"|{control}"
    return (f"{KIND}|{task}|{shift}|{policy}|{sha}|{seed_base}+{seeds}|" + ",".join(f"{a:g}" for a in alphas)
            + frame + extra)


def scene_for(task: str, shift: str) -> str:
    """Tasks without scene shifts (pick_cube) run their only scene."""
    return shift if CARDS[task].shifts == "tabletop" else "train"


def _task_job(store: str, task: str, shift: str, policies: dict[str, str], seeds: int, seed_base: int,
              alphas: tuple[float, ...], threads: int, carry_step=CARRY_STEP,
              control: str = "none", shift_files: tuple[str, ...] = ()) -> list[str]:
    from workers.simulators.maniskill import ManiSkillSimulator  # lazy: ManiSkill, after the render env

    ensure_render_env()
    set_threads(threads)
    for f in shift_files:  # a worker process of a spawn start registers the config's shifts again
        load_shift_file(f)
    scene = scene_for(task, shift)
    keys = {name: result_key(task, scene, name, weights_sha(ckpt), seeds, seed_base, alphas, carry_step, control)
            for name, ckpt in policies.items()}
    db = ResultStore(store)
    try:
        todo = {n: c for n, c in policies.items() if not db.has_diagnostic(keys[n])}
        if not todo:
            return [f"{task}/{scene}: all {len(policies)} policies already diagnosed"]
        t0 = time.perf_counter()
        sim = ManiSkillSimulator(task, shift=scene)
        try:
            probes = collect_probes(sim, range(seed_base, seed_base + seeds), carry_step=carry_step)
            probe = f"carry@{carry_label(carry_step)}" if probe_for(sim) == "carry" else "reach@0"
        finally:
            sim.close()
        probe_s = time.perf_counter() - t0
        lines = []
        for name, ckpt in todo.items():
            t1 = time.perf_counter()
            res = diagnose(load_policy(checkpoint_family(ckpt), ckpt), probes, alphas, control=control)
            res.update(task=task, shift=scene, policy=name, family=checkpoint_family(ckpt), seed_base=seed_base,
                       alphas=list(alphas), probe=probe, control=control, probe_s=probe_s,
                       policy_s=time.perf_counter() - t1)
            db.put_diagnostic(keys[name], KIND, res)
            lines.append(summary_line(res))
        return lines
    finally:
        db.close()


def summary_line(r: dict) -> str:
    f = r["fits"]["original"]
    cue = "-" if f["cue"] is None else f"{f['cue']['w']:+.2f} [{f['cue']['lo']:+.2f}, {f['cue']['hi']:+.2f}]"
    label = probe_label(r)
    frame = "" if label in (f"carry@{CARRY_STEP}", "reach@0") else f" ({label})"
    return (f"{r['task']}/{r['shift']}{frame} {r['policy']}: object {f['object']['w']:+.2f} "
            f"[{f['object']['lo']:+.2f}, {f['object']['hi']:+.2f}], cue {cue}, "
            f"W1(p, p_masked) {r['divergence_w1']['mean']:.3f}" + (f"  -- {r['flag']}" if r["flag"] else ""))


def run(config_path: str | Path, scale: str | None = None, seeds: int = 100, shift: str = "cue_broken",
        alphas: tuple[float, ...] = (0.5, 1.0), seed_base: int = 0, workers: int = 1, threads: int = 1,
        carry_step=CARRY_STEP, control: str = "none", out=print) -> int:
    """Diagnose every task x local policy of the config; returns how many results the store now holds."""

    cfg = load_config(config_path, scale=scale)  # registers the config's shift_files
    SHIFTS.get(shift)  # a clear error for an unknown scene, before any simulator starts
    carry_step = check_carry_step(carry_step)  # clear errors before any simulator starts
    check_control(control)
    if seeds < 3:
        raise ValueError(f"--seeds must be >= 3 (the fit needs a spread), got {seeds}")
    local = {n: c for n, c in cfg.policies.items() if not is_remote(c)}
    for n in sorted(set(cfg.policies) - set(local)):
        out(f"{n}: a remote policy; the reliance check runs on local checkpoints only (skipped)")
    jobs = [(cfg.store, t, shift, local, seeds, seed_base, tuple(alphas), threads, carry_step, control,
             tuple(cfg.shift_files)) for t in cfg.tasks]
    if workers <= 1:
        results = [_task_job(*j) for j in jobs]
    else:
        with ProcessPoolExecutor(min(workers, len(jobs))) as pool:
            results = list(pool.map(_task_job, *zip(*jobs, strict=True)))
    for lines in results:
        for line in lines:
            out(line)
    db = ResultStore(cfg.store, readonly=True)
    try:
        return len(db.diagnostics(KIND))
    finally:
        db.close()
