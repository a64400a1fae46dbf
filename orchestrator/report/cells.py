"""The one cell summariser: a sweep's finished trials -> one dict per cell (every field of the cell, the
study's x and series, success with Wilson intervals, gain and the paired comparison with the base on shared
seeds, Holm over the cells, costs and the per-step time budget). The console table, `pcd report`, the
dashboard and W&B all read these rows. Also the store-wide summaries built from the same pairing: every PCD
cell pooled by alpha, the cue cost, and the quickstart's one-line reading."""

from __future__ import annotations

from collections import defaultdict

from orchestrator.axes import AXES, cell_axes
from orchestrator.methods import is_baseline, method_of
from orchestrator.report.stats import holm, mcnemar_p, paired_difference, wilson
from orchestrator.spec import decoder_knobs
from orchestrator.studies import Study, setting, study_kind

# A cell row's own fields (and the CSV's first columns): who, where, and every axis a cell groups by.
CELL_FIELDS = ("task", *(a.name for a in AXES if a.scene and not a.optional), "policy", "family",
               *(a.name for a in cell_axes()))
# Optional scene axes (the episode cap): in a row, and in the CSV's last cell columns only where a row sets one,
# so the CSV of a store that never set one keeps its columns.
SCENE_EXTRAS = tuple(a.name for a in AXES if a.scene and a.optional)


def fallback_rate(rows: list[dict]) -> float | None:
    """Step-weighted share of steps where a default-preset safeguard decided; None where no trial recorded it
    (base trials, and trials stored before it was recorded)."""
    have = [r for r in rows if r.get("pcd_fallback") is not None]
    if not have:
        return None
    return sum(r["pcd_fallback"] * r["steps"] for r in have) / max(sum(r["steps"] for r in have), 1)


def mechanism(rows: list[dict]) -> dict | None:
    """What a cell's episodes did with the task's objects, from the mechanism fields trials store
    (workers.rollout.EpisodeResult); None where no trial has them (trials stored before they existed).
    ``trials``: how many have them. Shares are of those trials; distances are means in metres; the PCD
    deviations are means over the trials of each trial's mean and 90th percentile (action units; PCD trials
    only); ``fallback_by``: the share of steps whose pick each safeguard decided."""
    have = [r for r in rows if r.get("closest_gripper_m") is not None]
    if not have:
        return None
    grasped = [r["first_grasp_step"] for r in have if r.get("first_grasp_step") is not None]
    targets = [r["final_target_m"] for r in have if r.get("final_target_m") is not None]

    def mean(key: str) -> float | None:
        vals = [r[key] for r in have if r.get(key) is not None]
        return sum(vals) / len(vals) if vals else None

    steps = sum(r["steps"] for r in have)
    by: dict[str, float] = defaultdict(float)
    for r in have:
        for reason, n in (r.get("pcd_fallback_by") or {}).items():
            by[reason] += n / max(steps, 1)
    return {"trials": len(have), "grasped": len(grasped) / len(have),
            "first_grasp_step": sum(grasped) / len(grasped) if grasped else None,
            "held_at_end": sum(bool(r.get("held_at_end")) for r in have) / len(have),
            "closest_gripper_m": mean("closest_gripper_m"),
            "final_target_m": sum(targets) / len(targets) if targets else None,
            "dev_translation_mean": mean("pcd_dev_translation_mean"),
            "dev_translation_p90": mean("pcd_dev_translation_p90"),
            "dev_gripper_mean": mean("pcd_dev_gripper_mean"), "dev_gripper_p90": mean("pcd_dev_gripper_p90"),
            "fallback_by": dict(sorted(by.items())) if any(r.get("pcd_fallback_by") is not None for r in have)
            else None}


BUDGET = ("render", "physics", "policy", "mask", "transport", "queue")


def step_budget(rows: list[dict]) -> dict[str, float] | None:
    """Where a step's time goes, ms per step (step-weighted over the cell's trials): rendering and readback,
    physics and control, the policy's decision, masking, Ray transport (policy and masker round trips less
    their compute) and the replica's batching queue. None for trials stored before the sim split its time."""
    have = [r for r in rows if "physics_ms" in r.get("timings_ms", {})]
    if not have:
        return None
    mean = {k: _per_step_mean(have, k) for k in ("render_ms", "physics_ms", "policy_ms", "mask_ms", "transport_ms",
                                                 "mask_transport_ms", "queue_ms")}
    return {"render": mean["render_ms"], "physics": mean["physics_ms"], "policy": mean["policy_ms"],
            "mask": mean["mask_ms"] - mean["mask_transport_ms"],
            "transport": mean["transport_ms"] + mean["mask_transport_ms"], "queue": mean["queue_ms"]}


def _per_step_mean(rows: list[dict], key: str) -> float:
    """Step-weighted mean of a per-episode mean timing."""
    steps = sum(r["steps"] for r in rows)
    return sum(r["timings_ms"].get(key, 0.0) * r["steps"] for r in rows) / max(steps, 1)


def _rate(k: int, n: int) -> dict:
    r = wilson(k, n)
    return {"k": k, "n": n, "rate": r.rate, "low": r.low, "high": r.high}


def label(value) -> str:
    return "-" if value is None else (f"{value:g}" if isinstance(value, float) else str(value))


def summarise(results, study: Study | None = None, saliency: dict[str, float] | None = None,
              config: dict | None = None) -> list[dict]:
    """One dict per cell (sorted by the cell's fields): its fields, the study's x and series (``study``: the
    main table's when None), rates, gains, paired comparisons, costs, where `pcd saliency` ran the mean share
    of saliency inside the task objects (original frames), and where the study has one, the committed
    prediction (``config``: the sweep's, to find checkpoints)."""
    study = study or study_kind(None)
    cells: dict[tuple, list] = defaultdict(list)
    for spec, res in results:
        cells[spec.cell].append((spec, res))
    base_by_seed: dict[tuple, dict[int, dict]] = defaultdict(dict)
    for spec, res in results:
        if is_baseline(spec):
            base_by_seed[spec.pairing[:-1]][spec.seed] = res
    shas: dict[str, set] = defaultdict(set)
    for spec, _ in results:
        shas[spec.policy].add(spec.policy_sha)
    rows = []
    for _, members in sorted(cells.items(), key=lambda kv: tuple(str(x) for x in kv[0])):
        spec = members[0][0]
        row = _cell_row(study, members, saliency or {})
        if len(shas[spec.policy]) > 1:  # two checkpoints under one name: the label says which
            row["policy_label"] += f" {spec.weights_tag}"
        row["predicted"] = study.predict(spec, config or {}) if study.predict else None
        row.update(_against_base(row, members, base_by_seed.get(spec.pairing[:-1], {})))
        rows.append(row)
    _adjust(rows)
    return rows


def _cell_row(study: Study, members: list, saliency: dict[str, float]) -> dict:
    """A cell's fields, its place in the study, its rates and its costs."""
    spec = members[0][0]
    res = [r for _, r in members]
    n, steps = len(res), sum(r["steps"] for r in res)
    row = {f: getattr(spec, f) for f in (*CELL_FIELDS, *SCENE_EXTRAS)}
    row["policy_label"] = spec.policy_label
    keeps_x = callable(study.x) or study.x in ("shift", "method", "policy")  # axes base cells have too
    row["x"] = study.x_of(spec) if not is_baseline(spec) or keeps_x else "base"
    row["setting"] = setting(spec)
    row["decoder"] = decoder_knobs(spec)
    row["series"] = " / ".join(label(getattr(spec, f)) for f in study.series)
    row["any_step"] = _rate(sum(r["success_any"] for r in res), n)
    row["final_step"] = _rate(sum(r["success_final"] for r in res), n)
    row["mask_failure_rate"] = sum(r["mask_failures"] for r in res) / max(steps, 1)
    row["pcd_fallback"] = fallback_rate(res)
    row["mechanism"] = mechanism(res)
    row["policy_ms"] = _per_step_mean(res, "policy_ms")
    row["step_ms"] = sum(_per_step_mean(res, k) for k in ("policy_ms", "mask_ms", "env_ms"))
    row["budget_ms"] = step_budget(res)
    # what stood in for missing simulator assets (SIMPLER's stage, the gripper's SRDF), None where nothing did
    stand_ins = sorted({f"{k}: {r[k]}" for r in res for k in ("stage", "gripper")
                        if r.get(k) in ("substitute", "exclusions")})
    row["stand_ins"] = ", ".join(stand_ins) or None
    row["policy_rss_mb"] = max((r.get("policy_rss_mb", 0.0) for r in res), default=0.0)
    sal = [saliency[s.trial_id] for s, _ in members if s.trial_id in saliency]
    row["saliency_in_objects"] = float(sum(sal) / len(sal)) if sal else None
    row["saliency_episodes"] = len(sal)
    return row


def _against_base(row: dict, members: list, base: dict[int, dict]) -> dict:
    """The cell against the base on the same task, scene, policy and seeds: relative gain, exact McNemar p
    and the paired difference with its interval, at any step and at the final step."""
    spec = members[0][0]
    pairs = [(base[s.seed], r) for s, r in members if s.seed in base]
    out: dict = {}
    for key, metric in (("any", "success_any"), ("final", "success_final")):
        if is_baseline(spec) or not base:
            out[f"gain_{key}"], out[f"p_{key}"], out[f"diff_{key}"] = None, None, None
            continue
        b_rate = sum(r[metric] for r in base.values()) / len(base)
        rate = row["any_step" if key == "any" else "final_step"]["rate"]
        out[f"gain_{key}"] = (rate - b_rate) / b_rate if b_rate > 0 else None
        outcomes = [(bool(b[metric]), bool(r[metric])) for b, r in pairs]
        out[f"p_{key}"] = mcnemar_p(outcomes)
        diff = paired_difference(outcomes)
        out[f"diff_{key}"] = None if diff is None else {"diff": diff.diff, "low": diff.low, "high": diff.high,
                                                        "b": diff.b, "c": diff.c}
    out["pairs"] = len(pairs)
    return out


def _adjust(rows: list[dict]) -> None:
    """Holm over the study's cells (one family of tests), and x labels that tell apart two cells at one x of
    one series (a knob the study does not vary)."""
    for key in ("any", "final"):
        for row, adjusted in zip(rows, holm([r[f"p_{key}"] for r in rows]), strict=True):
            row[f"p_holm_{key}"] = adjusted
    seen: dict[tuple, int] = defaultdict(int)
    for row in rows:
        seen[row["series"], str(row["x"])] += 1
    for row in rows:
        if seen[row["series"], str(row["x"])] > 1:
            row["x"] = f"{row['x']} ({row['setting']})"


def pooled_by_alpha(results) -> list[dict]:
    """Every PCD trial of the store paired with the base trial of its task, scene, policy and seed, pooled by
    alpha: the paired difference (Newcombe's paired 95% interval) and the exact McNemar p over all such
    pairs. The main setting only, GT annotation and beta = 0 (other annotations and beta are studies of their
    own); cells share policies and seeds, so the pairs are not independent across cells: a summary, not a
    test of one cell."""
    base = {s.pairing: r for s, r in results if is_baseline(s)}
    pooled: dict[float, list] = defaultdict(list)
    cells: dict[float, set] = defaultdict(set)
    for spec, res in results:
        if not method_of(spec).contrasts or spec.annotator != "gt" or spec.beta != 0:
            continue
        b = base.get(spec.pairing)
        if b is not None:
            pooled[spec.alpha].append((bool(b["success_any"]), bool(res["success_any"])))
            cells[spec.alpha].add(spec.cell)
    out = []
    for alpha in sorted(pooled):
        d = paired_difference(pooled[alpha])
        out.append({"alpha": alpha, "cells": len(cells[alpha]), "pairs": d.n, "diff": d.diff, "low": d.low,
                    "high": d.high, "b": d.b, "c": d.c, "p": mcnemar_p(pooled[alpha])})
    return out


def broken_scene(shift: str) -> str:
    """The scene with the spurious cue placed at random that goes with a training scene: train ->
    cue_broken, beacon -> beacon_cue_broken, wide_faint -> wide_faint_cue_broken."""
    return "cue_broken" if shift == "train" else f"{shift}_cue_broken"


def cue_cost(results) -> list[dict]:
    """What breaking the cue costs the base policy: its episodes on a training scene paired by seed with
    the same seeds on that scene's cue-broken twin (broken - training, Newcombe's paired 95% interval,
    exact McNemar p; b: pairs won on the training scene only, c: on the broken scene only)."""
    base = {((s.task, s.policy, s.policy_sha), s.shift, s.seed): r for s, r in results if is_baseline(s)}
    scenes = sorted({(who, shift) for who, shift, _ in base})
    out = []
    for who, shift in scenes:
        task, policy, _ = who
        broken = broken_scene(shift)
        pairs = [(bool(r["success_any"]), bool(base[who, broken, seed]["success_any"]))
                 for (w, s, seed), r in base.items() if (w, s) == (who, shift) and (who, broken, seed) in base]
        if not pairs:
            continue
        d = paired_difference(pairs)
        out.append({"task": task, "policy": policy, "scene": shift, "broken": broken, "pairs": d.n,
                    "train_rate": sum(a for a, _ in pairs) / d.n, "broken_rate": sum(b for _, b in pairs) / d.n,
                    "diff": d.diff, "low": d.low, "high": d.high, "b": d.b, "c": d.c, "p": mcnemar_p(pairs)})
    return out


def episode_seconds(res: dict) -> float:
    """One finished episode's time in its simulator worker: steps x (env + mask + policy) + reset."""
    t = res.get("timings_ms", {})
    per_step = sum(t.get(k, 0.0) for k in ("env_ms", "mask_ms", "policy_ms"))
    return (res["steps"] * per_step + t.get("reset_ms", 0.0)) / 1e3


def scene(row: dict) -> str:
    """The scene, with what stood in for missing simulator assets (docs/bridge.md), so no table hides it."""
    capped = f" (<={row['max_steps']} steps)" if row.get("max_steps") else ""
    chunks = f" ({row['chunk_execution']} steps open loop)" if row.get("chunk_execution") else ""
    return row["shift"] + capped + chunks + (f" ({row['stand_ins']})" if row.get("stand_ins") else "")


def _where(spec) -> tuple[str, str, str]:
    return spec.task, scene({a: getattr(spec, a) for a in ("shift", *SCENE_EXTRAS)}), spec.policy_label


def reading(results: list[tuple]) -> str:
    """One line under a sweep's table: each PCD / CFG cell against the base on the seeds they share
    (any-step success, episodes won and lost, exact McNemar p), and what that many pairs can tell."""
    base = {s.pairing: r["success_any"] for s, r in results if is_baseline(s)}
    cells: dict[tuple, list[tuple[bool, bool]]] = defaultdict(list)
    for s, r in results:
        key = s.pairing
        if not is_baseline(s) and key in base:
            cells[s.cell].append((bool(base[key]), bool(r["success_any"])))
    if not cells:
        return "Reading: no cell has base trials on the same seeds to compare with."
    parts, significant = [], 0
    specs = {cell: next(s for s, _ in results if s.cell == cell) for cell in cells}
    # where the cells differ in task, scene or policy, each part names its own ("[move_near, dim]")
    differs = [len({_where(s)[i] for s in specs.values()}) > 1 for i in range(3)]
    for cell, pairs in sorted(cells.items(), key=lambda kv: tuple(str(x) for x in kv[0])):
        spec = specs[cell]
        d, p = paired_difference(pairs), mcnemar_p(pairs)
        significant += p < 0.05
        where = [w for w, shown in zip(_where(spec), differs, strict=True) if shown]
        what = " ".join(x for x in (
            f"[{', '.join(where)}]" if where else "",
            method_of(spec).words(spec),
            spec.annotator if spec.annotator not in (None, "gt") else "",
            spec.strategy if spec.strategy not in (None, "all") else "",
            "" if decoder_knobs(spec) == "-" else decoder_knobs(spec)) if x)
        parts.append(f"{what} {100 * d.diff:+.0f} pts (won {d.c}, lost {d.b} of {d.n} pairs, p {p:.2g})")
    verdict = (f"{significant} of {len(cells)} significant at p < 0.05 before any correction"
               if significant else f"none significant at p < 0.05 with {min(len(p) for p in cells.values())} pairs")
    return (f"Reading (vs base, same seeds): {'; '.join(parts)}; {verdict}. "
            "What PCD does to policies like these, measured on hundreds of seeds, and why: RESULTS.md.")
