"""Grid expansion: a validated sweep config -> the list of trial specs, in a stable order.

The base method ignores alpha, masker and inpainter, so its cells collapse to one per
(task, policy, decoder preset); duplicates are removed by trial id.
"""

from __future__ import annotations

import hashlib
import itertools
from functools import cache
from pathlib import Path

from orchestrator.config import SweepConfig
from orchestrator.spec import TrialSpec


@cache
def weights_sha(checkpoint: str) -> str:
    from workers.policies.base import WEIGHTS_FILE

    return hashlib.sha256((Path(checkpoint) / WEIGHTS_FILE).read_bytes()).hexdigest()[:16]


def expand(cfg: SweepConfig) -> list[TrialSpec]:
    specs: dict[str, TrialSpec] = {}
    for g in cfg.grids:
        for spec in _expand_grid(cfg, g):
            specs.setdefault(spec.trial_id, spec)
    return list(specs.values())


def _expand_grid(cfg: SweepConfig, g):
    for task, shift, (policy, ckpt), method, preset in itertools.product(
        cfg.tasks, g.shift, cfg.policies.items(), g.method, g.decoder_preset
    ):
        variants = (
            [(0.0, None, None, None, 0.0, None)]
            if method == "base"
            else list(itertools.product(g.alpha, g.annotator, g.tracker, g.inpainter, g.beta, g.strategy))
        )
        for (alpha, annotator, tracker, inpainter, beta, strategy), episode in itertools.product(
            variants, range(cfg.episodes)
        ):
            spec = TrialSpec(
                task=task,
                policy=policy,
                policy_sha=weights_sha(ckpt),
                method=method,
                alpha=float(alpha),
                annotator=annotator,
                tracker=tracker,
                inpainter=inpainter,
                beta=float(beta),
                strategy=strategy,
                decoder_preset=preset if method == "pcd" else "default",
                shift=shift,
                episode=episode,
                seed=cfg.seed_base + episode,
            )
            yield spec


def axis_sizes(cfg: SweepConfig) -> dict[str, int]:
    """Distinct values per axis over all sub-grids."""
    union = lambda field: len({v for g in cfg.grids for v in getattr(g, field)})  # noqa: E731
    return {
        "task": len(cfg.tasks),
        "policy": len(cfg.policies),
        "sub-grids": len(cfg.grids),
        **{
            f: union(f)
            for f in (
                "shift",
                "method",
                "alpha",
                "annotator",
                "tracker",
                "inpainter",
                "beta",
                "strategy",
                "decoder_preset",
            )
        },
        "episodes": cfg.episodes,
    }
