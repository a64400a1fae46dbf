"""Which families share a contract, in a module of its own so that a family's module can read it without
importing the family registry (workers/policies/__init__.py) that loads it."""

TOKEN_FAMILIES = ("ar", "control_token")  # the token contract (PCDTokenAgent); the rest sample actions
CONTROL_FAMILIES = ("control_token", "control_sample")  # the synthetic control: a config.json, no weights
# Each weighted family's config class (module, name: no torch needed to read a config) and the top-level module
# its net always has and no other family's does, so a checkpoint's weights can be matched to the family its
# config.json names from the safetensors header alone (tests/test_bad_input.py checks every shipped checkpoint).
CONFIG_CLASSES = {"ar": ("workers.policies.ar.configuration", "ARPolicyConfig"),
                  "diffusion": ("workers.policies.diffusion.configuration", "DiffusionPolicyConfig"),
                  "flow": ("workers.policies.flow.configuration", "FlowPolicyConfig")}
WEIGHT_MARKERS = {"ar": "token_embed", "diffusion": "denoiser", "flow": "pi0"}
