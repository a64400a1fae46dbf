"""The one decoder builder: a trial's decoding knobs -> the config its PCD agent applies, and the agent
that fits a policy's contract. Everything that decides (the orchestrator's simulator workers and policy
replicas, the benchmarks, the reliance check) builds its decoder here; trial specs stay plain data.

    decoder = build_decoder("diffusion", "pcd", alpha=1.0, seed=7)        # SampleDecoding(kde=KDEConfig(...))
    action, info = agent_for(policy).act(obs, masked_obs, instruction, decoder)
"""

from __future__ import annotations

from dataclasses import replace


def contrast_alpha(method: str, alpha: float) -> float:
    """The one owner of the rule "only PCD contrasts": every other method (base, CFG) decodes at α = 0."""
    return float(alpha) if method == "pcd" else 0.0


def build_decoder(family: str, method: str = "pcd", alpha: float = 1.0, preset: str = "default", *,
                  seed: int = 0, num_samples: int = 24, cfg_weight: float = 0.0, cfg_start: int = 0,
                  token: bool | None = None, plausibility: float | None = None, keep_threshold: float | None = None,
                  bandwidth_factor: float | None = None, contrast_dims=None):
    """Token contrast for token policies, sample decoding for the rest. ``preset="reference"`` is each
    family's own arithmetic: tokens -> OpenVLA's, diffusion -> Octo's, flow -> π0's; ``preset="exact"`` the
    paper's formula with no epsilon floor (workers.pcd.config). A knob left None is
    the preset's value; ``token`` (default: the family's contract) overrides the family's."""
    from workers.pcd.config import KDEConfig, TokenContrastConfig, contrast_dims_of
    from workers.pcd.sample_agent import SampleDecoding
    from workers.policies.families import TOKEN_FAMILIES

    alpha = contrast_alpha(method, alpha)
    reference = preset == "reference"
    exact = preset == "exact"
    dims = {} if contrast_dims is None else {"contrast_dims": contrast_dims_of(contrast_dims)}
    is_token = (family in TOKEN_FAMILIES) if token is None else token
    if is_token:
        # exact, for tokens, is the reference decode: it has no floor, and raw scores pick what log-softmax does
        cfg = TokenContrastConfig.reference(alpha=alpha) if reference or exact else TokenContrastConfig(alpha=alpha)
        return replace(cfg, **dims, **({} if plausibility is None else {"plausibility": plausibility}))
    if reference:
        kde = (KDEConfig.reference_pi0 if family == "flow" else KDEConfig.reference_octo)(alpha=alpha)
    else:
        kde = KDEConfig.exact(alpha=alpha) if exact else KDEConfig(alpha=alpha)
    knobs = {k: v for k, v in (("keep_threshold", keep_threshold), ("bandwidth_factor", bandwidth_factor))
             if v is not None}
    return SampleDecoding(kde=replace(kde, **dims, **knobs), num_samples=num_samples, seed=seed,
                          cfg_weight=cfg_weight if method == "cfg" else 0.0, cfg_start=cfg_start)


def trial_decoder(spec):
    """The decoder of a trial spec (any object with a TrialSpec's fields)."""
    return build_decoder(spec.family, spec.method, spec.alpha, spec.decoder_preset, seed=spec.seed,
                         num_samples=spec.num_samples, cfg_weight=spec.cfg_weight, cfg_start=spec.cfg_start,
                         plausibility=spec.plausibility, keep_threshold=spec.keep_threshold,
                         bandwidth_factor=spec.bandwidth_factor, contrast_dims=spec.contrast_dims)


def trial_window(spec):
    """When PCD acts in a trial's episode (``pcd_steps``, ``gripper_phase``); None = at every step."""
    from workers.pcd.config import PCDWindow

    if spec.pcd_steps is None and spec.gripper_phase is None:
        return None
    return PCDWindow(steps=spec.pcd_steps, gripper_phase=spec.gripper_phase or "always")


def policy_decoder(policy, alpha: float, seed: int = 0):
    """The default-preset decoder for a loaded policy at ``alpha`` (0: the base policy)."""
    from workers.policies.base import is_token_policy

    return build_decoder(getattr(policy, "family", "remote"), "pcd", alpha, seed=seed, token=is_token_policy(policy))


def agent_for(policy):
    """The PCD agent that fits the policy's contract: PCDTokenAgent for token policies, PCDSampleAgent for
    sample policies (diffusion, flow, a served π0)."""
    from workers.pcd.sample_agent import PCDSampleAgent
    from workers.pcd.token_agent import PCDTokenAgent
    from workers.policies.base import is_token_policy

    return PCDTokenAgent(policy) if is_token_policy(policy) else PCDSampleAgent(policy)
