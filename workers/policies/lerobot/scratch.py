"""LeRobot checkpoints with RANDOM weights, for the tests and benchmarks (no training: they exercise the loading
and sampling code, and their actions mean nothing), saved the way ``lerobot-train`` saves a ``pretrained_model``
folder (``save_pretrained`` of the policy and of its pre- and post-processor pipelines). In the LeRobot venv:

    python -m workers.policies.lerobot.scratch OUT diffusion act smolvla

OUT/diffusion: the reproduction's Diffusion Policy shape; OUT/act: a small ACT (deterministic at inference);
OUT/smolvla: a tiny SmolVLA (flow matching) on a tiny SmolVLM that this module also writes (OUT/smolvla_vlm:
its config, a word-level tokenizer and the image processor), since SmolVLM2's own cannot be downloaded here.
(π0 and π0.5 in lerobot 0.4.4 need the patched transformers that lerobot's `pi` extra pins from GitHub, which
the package registry does not serve.)
"""

import sys
from pathlib import Path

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
    "smolvla": dict(load_vlm_weights=False, num_vlm_layers=2, num_expert_layers=2, chunk_size=8, n_action_steps=8,
                    resize_imgs_with_padding=(64, 64), tokenizer_max_length=16),
    "act": dict(chunk_size=8, n_action_steps=8, dim_model=64, dim_feedforward=128, n_encoder_layers=1,
                n_decoder_layers=1, n_heads=2, latent_dim=8, pretrained_backbone_weights=None),
}


def tiny_vlm(out: Path) -> str:
    """A SmolVLM config and processor small enough for a test (2 text layers of width 64, one vision layer)."""
    from tokenizers import Tokenizer, models, pre_tokenizers  # lazy: transformers only where its models are built
    from transformers import (
        PreTrainedTokenizerFast,
        SmolVLMConfig,
        SmolVLMImageProcessor,
        SmolVLMProcessor,
        SmolVLMVideoProcessor,
    )

    special = ["<pad>", "<unk>", "<fake_token_around_image>", "<image>", "<global-img>", "<end_of_utterance>",
               "<video>"]
    words = ["put", "the", "spoon", "on", "plate", "pick", "up", "red", "cube", "carrot", "eggplant", "in", "basket",
             "towel", "stack"]
    tiles = [f"<row_{r}_col_{c}>" for r in range(1, 7) for c in range(1, 7)]
    vocab = {t: i for i, t in enumerate(special + words + tiles)}
    word_level = Tokenizer(models.WordLevel(vocab, unk_token="<unk>"))
    word_level.pre_tokenizer = pre_tokenizers.WhitespaceSplit()
    tokenizer = PreTrainedTokenizerFast(
        tokenizer_object=word_level, pad_token="<pad>", unk_token="<unk>",
        extra_special_tokens={"fake_image_token": "<fake_token_around_image>", "image_token": "<image>",
                              "global_image_token": "<global-img>", "end_of_utterance_token": "<end_of_utterance>"})
    images = SmolVLMImageProcessor(size={"longest_edge": 64}, max_image_size={"longest_edge": 64},
                                   do_image_splitting=False)
    SmolVLMProcessor(image_processor=images, tokenizer=tokenizer, video_processor=SmolVLMVideoProcessor(),
                     image_seq_len=4).save_pretrained(out)
    SmolVLMConfig(text_config={"model_type": "llama", "hidden_size": 64, "intermediate_size": 128,
                               "num_hidden_layers": 2, "num_attention_heads": 4, "num_key_value_heads": 2,
                               "head_dim": 16, "vocab_size": len(vocab)},
                  vision_config={"hidden_size": 32, "intermediate_size": 64, "num_hidden_layers": 1,
                                 "num_attention_heads": 2, "image_size": 64, "patch_size": 16},
                  scale_factor=2, image_token_id=vocab["<image>"]).save_pretrained(out)
    return str(out)


def build(kind: str, out: str) -> None:
    torch.manual_seed(0)
    settings = SETTINGS[kind]
    if kind == "smolvla":  # its VLM: the tiny local one, random weights (load_vlm_weights False)
        settings = {**settings, "vlm_model_name": tiny_vlm(Path(f"{out}_vlm"))}
    config = make_policy_config(
        kind, device="cpu",
        input_features={CAMERA: PolicyFeature(FeatureType.VISUAL, (3, 96, 96)),
                        "observation.state": PolicyFeature(FeatureType.STATE, (STATE_DIM,))},
        output_features={"action": PolicyFeature(FeatureType.ACTION, (ACTION_DIM,))}, **settings)
    policy = get_policy_class(kind)(config)
    stats = {"observation.state": {"min": torch.zeros(STATE_DIM), "max": torch.ones(STATE_DIM),
                                   "mean": torch.full((STATE_DIM,), 0.5), "std": torch.full((STATE_DIM,), 0.3)},
             "action": {"min": -torch.ones(ACTION_DIM), "max": torch.ones(ACTION_DIM),
                        "mean": torch.zeros(ACTION_DIM), "std": torch.full((ACTION_DIM,), 0.5)},
             CAMERA: {"mean": torch.full((3, 1, 1), 0.5), "std": torch.full((3, 1, 1), 0.25),
                      "min": torch.zeros((3, 1, 1)), "max": torch.ones((3, 1, 1))}}
    pre, post = make_pre_post_processors(config, dataset_stats=stats)
    for part in (policy, pre, post):
        part.save_pretrained(out)


if __name__ == "__main__":
    for name in sys.argv[2:]:  # one process for all (importing lerobot takes ~20 s)
        build(name, f"{sys.argv[1]}/{name}")
