"""The one decoder builder: a trial's decoding knobs -> the config its PCD agent applies, and the agent
that fits a policy's contract. Everything that decides (the orchestrator's simulator workers and policy
replicas, the benchmarks, the reliance check) builds its decoder here; trial specs stay plain data.

    decoder = build_decoder("diffusion", alpha=1.0, seed=7)        # SampleDecoding(kde=KDEConfig(...))
    action, info = agent_for(policy).act(obs, masked_obs, instruction, decoder)
"""

from __future__ import annotations

from dataclasses import replace

from workers.contract import is_token_policy
from workers.pcd.config import KDEConfig, PCDWindow, TokenContrastConfig, contrast_dims_of
from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding
from workers.pcd.token_agent import PCDTokenAgent
from workers.policies.families import FAMILIES, contract

# The decoder presets and each one's arithmetic version, bumped when a preset's arithmetic changes so that
# trials run under the old arithmetic are never merged with new ones (a trial stores it: preset_version):
# reference 2 = the corrected reference (independent token decodes, Octo ddof 0, π0's own preset); exact
# (the paper's formula, no epsilon floor) starts at 1; the default preset's trials carry none.
PRESETS: dict[str, int | None] = {"default": None, "reference": 2, "exact": 1}


def build_decoder(family: str, alpha: float = 1.0, preset: str = "default", *,
                  seed: int = 0, num_samples: int = 24, cfg_weight: float = 0.0, cfg_start: int = 0,
                  token: bool | None = None, plausibility: float | None = None, keep_threshold: float | None = None,
                  bandwidth_factor: float | None = None, contrast_dims=None, chunk_execution: int | None = None):
    """Token contrast for token policies, sample decoding for the rest. ``preset="reference"`` is each
    family's own arithmetic: tokens -> OpenVLA's, diffusion -> Octo's, flow -> π0's; ``preset="exact"`` the
    paper's formula with no epsilon floor (workers.pcd.config). A knob left None is
    the preset's value; ``token`` (default: the family's contract) overrides the family's. ``alpha`` and
    ``cfg_weight`` are taken as given: a trial's method has already set them (0 where it does not contrast or
    guide: orchestrator.axes)."""

    if preset not in PRESETS:
        raise ValueError(f"unknown decoder preset {preset!r} (choices: {', '.join(PRESETS)})")
    reference = preset == "reference"
    exact = preset == "exact"
    dims = {} if contrast_dims is None else {"contrast_dims": contrast_dims_of(contrast_dims)}
    is_token = contract(family) == "token" if token is None else token
    if is_token:
        # exact, for tokens, is the reference decode: it has no floor, and raw scores pick what log-softmax does
        cfg = TokenContrastConfig.reference(alpha=alpha) if reference or exact else TokenContrastConfig(alpha=alpha)
        return replace(cfg, **dims, **({} if plausibility is None else {"plausibility": plausibility}))
    if reference:
        pi0 = family in FAMILIES and FAMILIES[family].reference == "pi0"  # else Octo's (a served policy too)
        kde = (KDEConfig.reference_pi0 if pi0 else KDEConfig.reference_octo)(alpha=alpha)
    else:
        kde = KDEConfig.exact(alpha=alpha) if exact else KDEConfig(alpha=alpha)
    knobs = {k: v for k, v in (("keep_threshold", keep_threshold), ("bandwidth_factor", bandwidth_factor))
             if v is not None}
    return SampleDecoding(kde=replace(kde, **dims, **knobs), num_samples=num_samples, seed=seed,
                          cfg_weight=cfg_weight, cfg_start=cfg_start, chunk_execution=chunk_execution or 1)


def trial_decoder(spec):
    """The decoder of a trial spec (any object with a TrialSpec's fields)."""
    return build_decoder(spec.family, spec.alpha, spec.decoder_preset, seed=spec.seed,
                         num_samples=spec.num_samples, cfg_weight=spec.cfg_weight, cfg_start=spec.cfg_start,
                         plausibility=spec.plausibility, keep_threshold=spec.keep_threshold,
                         bandwidth_factor=spec.bandwidth_factor, contrast_dims=spec.contrast_dims,
                         chunk_execution=spec.chunk_execution)


def trial_window(spec):
    """When PCD acts in a trial's episode (``pcd_steps``, ``gripper_phase``); None = at every step."""
    if spec.pcd_steps is None and spec.gripper_phase is None:
        return None
    return PCDWindow(steps=spec.pcd_steps, gripper_phase=spec.gripper_phase or "always")


def policy_decoder(policy, alpha: float, seed: int = 0):
    """The default-preset decoder for a loaded policy at ``alpha`` (0: the base policy)."""
    return build_decoder(getattr(policy, "family", "remote"), alpha, seed=seed, token=is_token_policy(policy))


def agent_for(policy):
    """The PCD agent that fits the policy's contract: PCDTokenAgent for token policies, PCDSampleAgent for
    sample policies (diffusion, flow, a served π0)."""

    return PCDTokenAgent(policy) if is_token_policy(policy) else PCDSampleAgent(policy)
