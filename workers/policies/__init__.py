"""Policy families. ``load_policy(family, checkpoint)`` builds one from a local checkpoint directory."""

from __future__ import annotations

from workers.registry import Registry

POLICY_FAMILIES: Registry = Registry("policy family")


@POLICY_FAMILIES.register("ar")
def _load_ar(checkpoint: str):
    from workers.policies.ar.policy import ARPolicy

    return ARPolicy.from_checkpoint(checkpoint)


def load_policy(family: str, checkpoint: str):
    return POLICY_FAMILIES.get(family)(checkpoint)
