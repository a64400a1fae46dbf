"""Grid expansion: a validated sweep config -> the list of trial specs, in a stable order.

Each method uses only the axes that mean something for it, so cells never multiply by axes a
method ignores: ``base`` has no masking and alpha 0; ``pcd`` varies alpha and the masking axes;
``cfg`` (diffusion / flow only) varies the guidance weight and start step and the masking axes.
``num_samples`` applies to sample-based families only. Duplicates are removed by trial id.
"""

from __future__ import annotations

import hashlib
import itertools
from functools import cache
from pathlib import Path

from orchestrator.axes import Grid
from orchestrator.config import SweepConfig
from orchestrator.spec import DECODER_AXES, MASKING_AXES, PRESET_VERSION, TrialSpec
from workers.pcd.build import contrast_alpha
from workers.policies.families import TOKEN_FAMILIES

NO_MASKING = dict(annotator=None, tracker=None, inpainter=None, beta=0.0, strategy=None)


@cache
def weights_sha(checkpoint: str) -> str:
    """The checkpoint's weights hash (a remote policy: its address and metadata; a checkpoint with no
    weights, the synthetic control: its config.json), part of every trial id."""
    from orchestrator.config import is_remote, remote_metadata
    from workers.policies import CONTROL_FAMILIES, checkpoint_family
    from workers.policies.base import CONFIG_FILE, WEIGHTS_FILE

    if is_remote(checkpoint):
        import json

        meta = json.dumps(remote_metadata(checkpoint), sort_keys=True, default=str)
        return hashlib.sha256(f"{checkpoint}|{meta}".encode()).hexdigest()[:16]
    weights = Path(checkpoint) / WEIGHTS_FILE
    if not weights.exists() and checkpoint_family(checkpoint) in CONTROL_FAMILIES:
        weights = Path(checkpoint) / CONFIG_FILE
    return hashlib.sha256(weights.read_bytes()).hexdigest()[:16]


def expand(cfg: SweepConfig) -> list[TrialSpec]:
    specs: dict[str, TrialSpec] = {}
    for g in cfg.grids:
        for spec in _expand_grid(cfg, g):
            specs.setdefault(spec.trial_id, spec)
    return list(specs.values())


def _product(**axes) -> list[dict]:
    return [dict(zip(axes, values, strict=True)) for values in itertools.product(*axes.values())]


def _method_variants(g: Grid, method: str, sampled: bool) -> list[dict]:
    masking = _product(**{a: getattr(g, a) for a in MASKING_AXES})
    samples = _product(num_samples=g.num_samples if sampled else [0])
    if method == "base":  # alpha: contrast_alpha's rule, only PCD contrasts (a base or CFG trial stores 0)
        knobs = [dict(alpha=contrast_alpha(method, 0.0), cfg_weight=0.0, cfg_start=0, **NO_MASKING)]
    elif method == "pcd":
        knobs = [dict(alpha=contrast_alpha(method, a), cfg_weight=0.0, cfg_start=0, **m)
                 for a in g.alpha for m in masking]
    else:  # cfg
        knobs = [dict(alpha=contrast_alpha(method, 0.0), cfg_weight=w, cfg_start=k, **m)
                 for w in g.cfg_weight for k in g.cfg_start for m in masking]
    return [{**k, **s} for k in knobs for s in samples]


# Decoder axes that mean nothing for a family: token policies have no KDE, sample policies no token cutoff.
_NOT_FOR = {True: ("plausibility",), False: ("keep_threshold", "bandwidth_factor")}


def _decoder_variants(g: Grid, method: str, sampled: bool) -> list[dict]:
    if method != "pcd":
        return [dict.fromkeys(DECODER_AXES)]
    axes = {a: [None] if a in _NOT_FOR[sampled] else getattr(g, a) for a in DECODER_AXES}
    return _product(**axes)


def _expand_grid(cfg: SweepConfig, g: Grid):
    tasks = [t for t in cfg.tasks if g.tasks is None or t in g.tasks]
    policies = [(k, v) for k, v in cfg.policies.items() if g.policies is None or k in g.policies]
    for task, shift, (policy, ckpt), method, preset in itertools.product(
            tasks, g.shift, policies, g.method, g.decoder_preset):
        family = cfg.family(policy)
        sampled = family not in TOKEN_FAMILIES
        preset = preset if method == "pcd" else "default"
        variants = itertools.product(_method_variants(g, method, sampled), _decoder_variants(g, method, sampled))
        for (knobs, decoder), episode in itertools.product(variants, range(cfg.episodes)):
            yield TrialSpec(task=task, policy=policy, family=family, policy_sha=weights_sha(ckpt), method=method,
                            decoder_preset=preset, preset_version=PRESET_VERSION.get(preset), shift=shift,
                            episode=episode, seed=cfg.seed_base + episode, **decoder,
                            **{**knobs, "alpha": float(knobs["alpha"]), "beta": float(knobs["beta"])})


def _hashable(v):
    return tuple(v) if isinstance(v, list) else v


def axis_sizes(cfg: SweepConfig) -> dict[str, int]:
    """Distinct values per axis over all sub-grids."""
    axes = ("shift", "method", "alpha", *MASKING_AXES, "cfg_weight", "cfg_start", "num_samples", "decoder_preset",
            *DECODER_AXES)
    union = {a: len({_hashable(v) for g in cfg.grids for v in getattr(g, a)}) for a in axes}
    return {"task": len(cfg.tasks), "policy": len(cfg.policies), "sub-grids": len(cfg.grids), **union,
            "episodes": cfg.episodes}
