"""Configuration of the in-house flow-matching policy: transformers' π0 (`PI0ForConditionalGeneration`)
with a small config, trained here from scratch."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from workers.policies.cameras import check_action_scale, check_cameras


@dataclass(frozen=True)
class FlowPolicyConfig:
    """A SigLIP vision tower and a Gemma prefix model (PaliGemma layout) plus a Gemma action expert of
    the same depth and width, as in π0, shrunk to CPU size. ``vocab_size`` word ids come from the
    project's tokenizer; one extra id marks image tokens. ``sample_steps`` Euler steps at inference."""

    image_size: int = 128
    patch_size: int = 16
    horizon: int = 4
    action_dim: int = 7
    proprio_dim: int = 5
    vocab_size: int = 1024
    max_words: int = 16
    cameras: tuple[str, ...] = ("base_camera",)  # the views it sees; more than one = multi-view
    hidden: int = 128
    layers: int = 2
    heads: int = 4
    head_dim: int = 32
    vision_layers: int = 2
    sample_steps: int = 10
    # Per-dim divisor of the actions the network learns and samples (workers.policies.data.action_scale, set
    # by `pcd train` from the demos); None: actions as the controller takes them (checkpoints from before it).
    action_scale: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "cameras", check_cameras(self.cameras))
        if self.action_scale is not None:
            object.__setattr__(self, "action_scale", check_action_scale(self.action_scale, self.action_dim))
        for name, value in asdict(self).items():
            if name not in ("cameras", "action_scale") and value <= 0:
                raise ValueError(f"FlowPolicyConfig.{name} must be > 0, got {value!r}")
        if self.image_size % self.patch_size:
            raise ValueError(f"image_size {self.image_size} is not a multiple of patch_size {self.patch_size}")

    @property
    def image_token_id(self) -> int:
        return self.vocab_size

    @property
    def image_tokens(self) -> int:
        return (self.image_size // self.patch_size) ** 2

    def to_dict(self) -> dict:
        return asdict(self)

    def pi0_config(self):
        from transformers import PI0Config  # lazy: transformers only where its models are built

        from workers.policies.encoders import siglip_vision_fields  # lazy: it imports torch

        text = dict(model_type="gemma", vocab_size=self.vocab_size + 1, hidden_size=self.hidden,
                    intermediate_size=2 * self.hidden, num_hidden_layers=self.layers,
                    num_attention_heads=self.heads, num_key_value_heads=1, head_dim=self.head_dim, pad_token_id=0)
        vision = dict(model_type="siglip_vision_model", **siglip_vision_fields(
            self.hidden, self.vision_layers, self.heads, self.image_size, self.patch_size))
        vlm = dict(model_type="paligemma", text_config=text, vision_config=vision,
                   image_token_index=self.image_token_id, vocab_size=self.vocab_size + 1,
                   projection_dim=self.hidden, hidden_size=self.hidden)
        return PI0Config(vlm_config=vlm, dit_config=dict(text, vocab_size=8), chunk_size=self.horizon,
                         max_state_dim=self.proprio_dim, max_action_dim=self.action_dim,
                         num_inference_steps=self.sample_steps)
