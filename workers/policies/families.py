"""What each policy family can do, in a module of its own so that the orchestrator and a family's own module
can read it without importing the family registry (workers/policies/__init__.py) that loads it.

A family's entry is the one place that says its decoding contract (action tokens or sampled actions), whether
it can be trained here and with which classes, whether classifier-free guidance applies (a denoiser to
guide), whose arithmetic its ``reference`` preset reproduces, and whether it is the synthetic control.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Family:
    name: str
    contract: str  # "token": PCDTokenAgent contrasts token scores; "sample": PCDSampleAgent, KDE-PM over N samples
    reference: str  # whose arithmetic the reference preset reproduces: "openvla", "octo" or "pi0" (workers.pcd)
    guidable: bool = False  # has a denoiser, so method cfg applies
    control: bool = False  # the synthetic control: a config.json, no weights
    # trainable families: the package holding configuration.py (config class) and modeling.py (net class), and
    # the top-level module its net always has and no other family's does, so a checkpoint's weights can be
    # matched to the family its config.json names from the safetensors header alone
    package: str | None = None
    classes: tuple[str, str] | None = None  # (config class, net class)
    weight_marker: str | None = None

    @property
    def trainable(self) -> bool:
        return self.package is not None


FAMILIES: dict[str, Family] = {f.name: f for f in (
    Family("ar", "token", "openvla", package="workers.policies.ar", classes=("ARPolicyConfig", "ARPolicyNet"),
           weight_marker="token_embed"),
    Family("diffusion", "sample", "octo", guidable=True, package="workers.policies.diffusion",
           classes=("DiffusionPolicyConfig", "DiffusionPolicyNet"), weight_marker="denoiser"),
    Family("flow", "sample", "pi0", guidable=True, package="workers.policies.flow",
           classes=("FlowPolicyConfig", "FlowPolicyNet"), weight_marker="pi0"),
    # LeRobot policies (lerobot's own classes, in the LeRobot venv; workers.policies.lerobot): trained with
    # lerobot's training loop, not `pcd train`; the authors' LeRobot port decodes with the torch path's arithmetic
    Family("lerobot", "sample", "pi0"),
    Family("control_token", "token", "openvla", control=True),
    Family("control_sample", "sample", "octo", control=True),
)}

TOKEN_FAMILIES = tuple(n for n, f in FAMILIES.items() if f.contract == "token")
CONTROL_FAMILIES = tuple(n for n, f in FAMILIES.items() if f.control)
TRAINABLE = tuple(n for n, f in FAMILIES.items() if f.trainable)
GUIDABLE = tuple(n for n, f in FAMILIES.items() if f.guidable)
CONFIG_CLASSES = {n: (f"{f.package}.configuration", f.classes[0]) for n, f in FAMILIES.items() if f.trainable}
WEIGHT_MARKERS = {n: f.weight_marker for n, f in FAMILIES.items() if f.trainable}


def contract(family: str) -> str:
    """A family's decoding contract; a family this table does not hold (a served policy says its own in its
    metadata) samples."""
    f = FAMILIES.get(family)
    return f.contract if f else "sample"
