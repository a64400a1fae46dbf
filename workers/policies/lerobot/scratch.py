"""LeRobot checkpoints with RANDOM weights, for the tests and benchmarks (no training: they exercise the loading
and sampling code, and their actions mean nothing), saved the way ``lerobot-train`` saves a ``pretrained_model``
folder (``save_pretrained`` of the policy and of its pre- and post-processor pipelines). In the LeRobot venv:

    python -m workers.policies.lerobot.scratch OUT diffusion act   # OUT/diffusion: the recipe's Diffusion Policy
                                                                   # shape; OUT/act: a small ACT (deterministic)
"""

import sys

import torch
from lerobot.configs.types import FeatureType, PolicyFeature
from lerobot.policies.factory import get_policy_class, make_policy_config, make_pre_post_processors

CAMERA = "observation.images.base_camera"  # the tabletop tasks' policy view
STATE_DIM, ACTION_DIM = 5, 7

SETTINGS = {
    # the reproduction's recipe (docs/policies.md): ResNet18, 96 px, crop 84, n_obs_steps 2, horizon 32,
    # n_action_steps 16, down_dims (64, 128, 256), DDIM 10 steps; no pretrained backbone here (random)
    "diffusion": dict(n_obs_steps=2, horizon=32, n_action_steps=16, down_dims=(64, 128, 256), crop_shape=(84, 84),
                      pretrained_backbone_weights=None, noise_scheduler_type="DDIM", num_inference_steps=10),
    "act": dict(chunk_size=8, n_action_steps=8, dim_model=64, dim_feedforward=128, n_encoder_layers=1,
                n_decoder_layers=1, n_heads=2, latent_dim=8, pretrained_backbone_weights=None),
}


def build(kind: str, out: str) -> None:
    torch.manual_seed(0)
    config = make_policy_config(
        kind, device="cpu",
        input_features={CAMERA: PolicyFeature(FeatureType.VISUAL, (3, 96, 96)),
                        "observation.state": PolicyFeature(FeatureType.STATE, (STATE_DIM,))},
        output_features={"action": PolicyFeature(FeatureType.ACTION, (ACTION_DIM,))}, **SETTINGS[kind])
    policy = get_policy_class(kind)(config)
    stats = {"observation.state": {"min": torch.zeros(STATE_DIM), "max": torch.ones(STATE_DIM),
                                   "mean": torch.full((STATE_DIM,), 0.5), "std": torch.full((STATE_DIM,), 0.3)},
             "action": {"min": -torch.ones(ACTION_DIM), "max": torch.ones(ACTION_DIM),
                        "mean": torch.zeros(ACTION_DIM), "std": torch.full((ACTION_DIM,), 0.5)},
             CAMERA: {"mean": torch.full((3, 1, 1), 0.5), "std": torch.full((3, 1, 1), 0.25)}}
    pre, post = make_pre_post_processors(config, dataset_stats=stats)
    for part in (policy, pre, post):
        part.save_pretrained(out)


if __name__ == "__main__":
    for name in sys.argv[2:]:  # one process for all (importing lerobot takes ~20 s)
        build(name, f"{sys.argv[1]}/{name}")
