"""Policy families. ``load_policy(family, checkpoint)`` builds one from a local checkpoint directory."""

from __future__ import annotations

from workers.registry import Registry

POLICY_FAMILIES: Registry = Registry("policy family")


@POLICY_FAMILIES.register("ar")
def _load_ar(checkpoint: str):
    from workers.policies.ar.policy import ARPolicy

    return ARPolicy.from_checkpoint(checkpoint)


@POLICY_FAMILIES.register("diffusion")
def _load_diffusion(checkpoint: str):
    from workers.policies.diffusion.policy import DiffusionPolicy

    return DiffusionPolicy.from_checkpoint(checkpoint)


@POLICY_FAMILIES.register("flow")
def _load_flow(checkpoint: str):
    from workers.policies.flow.policy import FlowPolicy

    return FlowPolicy.from_checkpoint(checkpoint)


@POLICY_FAMILIES.register("control_token")
def _load_control_token(checkpoint: str):
    from workers.policies.control import ControlTokenPolicy

    return ControlTokenPolicy.from_checkpoint(checkpoint)


@POLICY_FAMILIES.register("control_sample")
def _load_control_sample(checkpoint: str):
    from workers.policies.control import ControlSamplePolicy

    return ControlSamplePolicy.from_checkpoint(checkpoint)


TOKEN_FAMILIES = ("ar", "control_token")  # the token contract (PCDTokenAgent); the rest sample actions
CONTROL_FAMILIES = ("control_token", "control_sample")  # the synthetic control: a config.json, no weights


def checkpoint_family(checkpoint: str) -> str:
    """The family a checkpoint directory was written for (its config.json says)."""
    import json
    from pathlib import Path

    return json.loads((Path(checkpoint) / "config.json").read_text())["family"]


def load_policy(family: str, checkpoint: str):
    """A local checkpoint directory, or ``ws://host:port`` for a policy served with openpi's protocol."""
    if checkpoint.startswith(("ws://", "wss://")):
        from workers.remote.client import RemotePolicy

        policy = RemotePolicy(checkpoint)
        if family not in ("remote", policy.family):
            raise ValueError(f"{checkpoint} serves a {policy.family!r} policy, not {family!r}")
        return policy
    return POLICY_FAMILIES.get(family)(checkpoint)
