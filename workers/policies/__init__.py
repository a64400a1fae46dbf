"""Policy families. ``load_policy(family, checkpoint)`` builds one from a local checkpoint directory.

Each family's module is imported by its loader, lazily: the families import torch and their nets, and the
orchestrator reads checkpoints (family, weights hash, header checks) without them. The remote client
(websockets, msgpack) is imported where a ``ws://`` policy is met."""

from __future__ import annotations

import importlib
import json
from pathlib import Path

from safetensors import SafetensorError, safe_open

from workers.policies.base import CONFIG_FILE, WEIGHTS_FILE, CheckpointError, config_from_dict
from workers.policies.families import CONFIG_CLASSES, CONTROL_FAMILIES, WEIGHT_MARKERS
from workers.policies.lerobot import FAMILY as LEROBOT
from workers.policies.lerobot import is_lerobot_config, lerobot_info
from workers.registry import Registry
from workers.remote import is_remote

POLICY_FAMILIES: Registry = Registry("policy family")


@POLICY_FAMILIES.register("ar")
def _load_ar(checkpoint: str):
    from workers.policies.ar.policy import ARPolicy  # lazy: each family's torch, by its loader

    return ARPolicy.from_checkpoint(checkpoint)


@POLICY_FAMILIES.register("diffusion")
def _load_diffusion(checkpoint: str):
    from workers.policies.diffusion.policy import DiffusionPolicy  # lazy: each family's torch, by its loader

    return DiffusionPolicy.from_checkpoint(checkpoint)


@POLICY_FAMILIES.register("flow")
def _load_flow(checkpoint: str):
    from workers.policies.flow.policy import FlowPolicy  # lazy: each family's torch, by its loader

    return FlowPolicy.from_checkpoint(checkpoint)


@POLICY_FAMILIES.register("lerobot")
def _load_lerobot(checkpoint: str):
    from workers.policies.lerobot.host import load_lerobot  # the LeRobot venv's server, in a child process

    return load_lerobot(checkpoint)


@POLICY_FAMILIES.register("control_token")
def _load_control_token(checkpoint: str):
    from workers.policies.control import ControlTokenPolicy  # lazy: each family's torch, by its loader

    return ControlTokenPolicy.from_checkpoint(checkpoint)


@POLICY_FAMILIES.register("control_sample")
def _load_control_sample(checkpoint: str):
    from workers.policies.control import ControlSamplePolicy  # lazy: each family's torch, by its loader

    return ControlSamplePolicy.from_checkpoint(checkpoint)




def _checkpoint_meta(checkpoint: str) -> dict:
    """A local checkpoint's config.json, or a CheckpointError naming what is wrong with it."""
    path = Path(checkpoint) / CONFIG_FILE
    if not path.is_file():
        where = (f"checkpoint {checkpoint}: no {CONFIG_FILE}" if Path(checkpoint).is_dir()
                 else f"no checkpoint at {checkpoint}")
        raise CheckpointError(f"{where} (expected the folder `pcd train` writes: config.json + model.safetensors)")
    try:
        meta = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise CheckpointError(f"checkpoint {checkpoint}: {CONFIG_FILE} is not valid JSON ({err})") from err
    return meta if isinstance(meta, dict) else {}


def checkpoint_family(checkpoint: str) -> str:
    """The family a checkpoint was written for: a directory's config.json says (CheckpointError naming the
    directory where config.json is missing, is not JSON, or names no family); a served policy
    (``ws://``) says in its metadata ("remote" where it does not)."""
    if is_remote(checkpoint):
        from workers.remote.client import remote_metadata  # lazy: websockets, only for a ws:// policy

        return str(remote_metadata(checkpoint).get("family", "remote"))
    meta = _checkpoint_meta(checkpoint)
    if is_lerobot_config(meta):  # lerobot-train's pretrained_model folder: a "type", no "family"
        return LEROBOT
    family = meta.get("family")
    if not isinstance(family, str):
        raise CheckpointError(f"checkpoint {checkpoint}: {CONFIG_FILE} names no policy family (a 'family' field)")
    return family


def checkpoint_horizon(checkpoint: str) -> int | None:
    """The action chunk a sample policy predicts (its config's ``horizon``; a served policy's metadata), None
    where the checkpoint does not say (a token policy, a served policy that does not advertise one)."""
    if is_remote(checkpoint):
        from workers.remote.client import remote_metadata  # lazy: websockets, only for a ws:// policy

        horizon = remote_metadata(checkpoint).get("horizon")
    elif is_lerobot_config(meta := _checkpoint_meta(checkpoint)):
        horizon = lerobot_info(checkpoint).n_action_steps  # the chunk it executes (its prediction horizon is longer)
    else:
        config = meta.get("config")
        horizon = config.get("horizon") if isinstance(config, dict) else None
    return None if horizon is None else int(horizon)


def check_checkpoint(checkpoint: str) -> str:
    """A local checkpoint, checked without loading it (before Ray starts a sweep, or `pcd serve` its
    server): its config.json names a known family and, for a family with weights, model.safetensors'
    header is whole (a truncated or overwritten file fails here, not in every trial). Returns the family."""
    family = checkpoint_family(checkpoint)
    if family not in POLICY_FAMILIES.names():
        raise CheckpointError(f"checkpoint {checkpoint}: unknown policy family {family!r} "
                              f"(known: {', '.join(POLICY_FAMILIES.names())})")
    if family in CONTROL_FAMILIES:
        return family
    weights = Path(checkpoint) / WEIGHTS_FILE
    if not weights.is_file():
        raise CheckpointError(f"checkpoint {checkpoint}: no {WEIGHTS_FILE}")
    try:
        with safe_open(str(weights), "np") as f:  # the header (it must cover the file); "np" keeps torch out
            tops = {k.split(".")[0] for k in f.keys()}  # noqa: SIM118 (a safetensors handle, not a dict)
    except (SafetensorError, OSError) as err:
        raise CheckpointError(f"checkpoint {checkpoint}: {WEIGHTS_FILE} is damaged ({err})") from err
    _check_config_values(checkpoint, family)
    _check_weights_family(checkpoint, family, tops)
    return family


def _check_config_values(checkpoint: str, family: str) -> None:
    """config.json's ``config`` builds the family's config (its own checks: types, ranges, known fields)."""
    if family not in CONFIG_CLASSES:
        return
    module, name = CONFIG_CLASSES[family]
    data = json.loads((Path(checkpoint) / CONFIG_FILE).read_text()).get("config")
    try:
        if not isinstance(data, dict):
            raise ValueError("its 'config' field is not a JSON object")
        config_from_dict(getattr(importlib.import_module(module), name), data)
    except (TypeError, ValueError) as err:
        raise CheckpointError(f"checkpoint {checkpoint}: {CONFIG_FILE} does not describe a policy of family "
                              f"{family!r} ({err})") from err


def _check_weights_family(checkpoint: str, family: str, tops: set[str]) -> None:
    """The weights are the family's own: its net's marker module is there, no other family's is."""
    if family not in WEIGHT_MARKERS:
        return
    found = [f for f, marker in WEIGHT_MARKERS.items() if marker in tops]
    if found != [family]:
        what = f"the weights of a {found[0]} policy" if len(found) == 1 else "weights of no known family"
        raise CheckpointError(f"checkpoint {checkpoint}: config.json says {family!r}, but {WEIGHTS_FILE} holds "
                              f"{what} (its modules: {', '.join(sorted(tops))})")


def load_policy(family: str, checkpoint: str):
    """A local checkpoint directory, or ``ws://host:port`` for a policy served with openpi's protocol."""
    if is_remote(checkpoint):
        from workers.remote.client import RemotePolicy  # lazy: websockets, only for a ws:// policy

        policy = RemotePolicy(checkpoint)
        if family not in ("remote", policy.family):
            raise ValueError(f"{checkpoint} serves a {policy.family!r} policy, not {family!r}")
        return policy
    return POLICY_FAMILIES.get(family)(checkpoint)
