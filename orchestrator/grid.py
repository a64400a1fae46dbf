"""Grid expansion: a validated sweep config -> the list of trial specs, in a stable order.

Each method varies only the axes that apply to it (each axis's declaration, orchestrator.axes), so cells never
multiply by axes a method ignores: ``base`` has no masking and alpha 0; ``pcd`` varies alpha, the masking axes
and the decoder's knobs; ``cfg`` (diffusion / flow only) the guidance weight and start step and the masking
axes. An axis for one family contract (``num_samples``: sample policies) sits at its ``off`` value for the
other. Duplicates are removed by trial id.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from functools import cache
from pathlib import Path

from orchestrator.axes import Axis, grid_axes
from orchestrator.config import SweepConfig, is_remote, remote_metadata
from orchestrator.methods import METHODS
from orchestrator.spec import TrialSpec
from workers.pcd.build import PRESETS
from workers.policies import checkpoint_family
from workers.policies.base import CONFIG_FILE, WEIGHTS_FILE
from workers.policies.families import CONTROL_FAMILIES, contract


@cache
def weights_sha(checkpoint: str) -> str:
    """The checkpoint's weights hash (a remote policy: its address and metadata; a checkpoint with no
    weights, the synthetic control: its config.json), part of every trial id."""
    if is_remote(checkpoint):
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


def _values(g, a: Axis, method, family_contract: str) -> list:
    return getattr(g, a.name) if a.used_by(method, family_contract) else [a.off]


def _expand_grid(cfg: SweepConfig, g):
    """Trials in a stable order: task, scene, policy, method, then the axes' table order, then the episode."""
    tasks = [t for t in cfg.tasks if g.tasks is None or t in g.tasks]
    policies = [(k, v) for k, v in cfg.policies.items() if g.policies is None or k in g.policies]
    axes = [a for a in grid_axes() if not a.scene and a.name != "method"]
    scenes = [a for a in grid_axes() if a.scene]
    for task, *scene, (policy, ckpt), name in itertools.product(
            tasks, *(getattr(g, a.name) for a in scenes), policies, g.method):
        family, method = cfg.family(policy), METHODS.get(name)
        # a scene axis of one family contract (chunk_execution) sits at its off value for the other; the
        # repeats this makes are removed by trial id
        fixed = dict(task=task, policy=policy, family=family, policy_sha=weights_sha(ckpt), method=name,
                     **{a.name: v if a.used_by(method, contract(family)) else a.off
                        for a, v in zip(scenes, scene, strict=True)})
        grid = [_values(g, a, method, contract(family)) for a in axes]
        for values in itertools.product(*grid):
            knobs = dict(zip((a.name for a in axes), values, strict=True))
            for episode in range(cfg.episodes):
                yield TrialSpec(**fixed, **knobs, preset_version=PRESETS[knobs["decoder_preset"]],
                                max_steps=cfg.max_steps, episode=episode, seed=cfg.seed_base + episode)


def _hashable(v):
    return tuple(v) if isinstance(v, list) else v


def axis_sizes(cfg: SweepConfig) -> dict[str, int]:
    """Distinct values per axis over all sub-grids."""
    union = {a.name: len({_hashable(v) for g in cfg.grids for v in getattr(g, a.name)}) for a in grid_axes()}
    return {"task": len(cfg.tasks), "policy": len(cfg.policies), "sub-grids": len(cfg.grids), **union,
            "episodes": cfg.episodes}
