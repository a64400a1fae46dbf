"""Configuration of the in-house diffusion policy (Octo-style: a denoising head over an action chunk)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from workers.policies.cameras import check_action_scale, check_cameras

PREDICTIONS = ("epsilon", "sample")


@dataclass(frozen=True)
class DiffusionPolicyConfig:
    """DDPM training with ``train_steps`` noise levels (cosine schedule); DDIM sampling (eta = 0)
    in ``sample_steps`` steps. Raise ``sample_steps`` for smoother samples, lower it for speed.
    ``encoder``: ``cnn`` (the spatial-softmax CNN, ``channels`` / ``keypoints``) or ``vit`` (a SigLIP
    tower of ``vision_layers`` layers, ``vision_hidden`` wide, ``patch_size`` patches, ``heads`` heads;
    Octo's design is a transformer backbone under a diffusion head).
    ``prediction``: what the denoiser outputs and the loss compares, ``epsilon`` (the noise, DDPM's and
    Octo's choice) or ``sample`` (the clean action chunk, Diffusion Policy's other option). Written as
    an error on the clean chunk, the epsilon loss weighs each noise level by its signal-to-noise ratio,
    which is near 0 at the high noise levels where the sample's coarse shape (e.g. which way to carry)
    is decided; the sample loss weighs every level alike (the cue study's attempt 20)."""

    image_size: int = 128
    horizon: int = 4
    action_dim: int = 7
    proprio_dim: int = 5
    vocab_size: int = 1024
    max_words: int = 16
    cameras: tuple[str, ...] = ("base_camera",)  # the views it sees; more than one = multi-view
    channels: int = 32
    keypoints: int = 32
    encoder: str = "cnn"  # cnn | vit
    patch_size: int = 16
    vision_hidden: int = 128
    vision_layers: int = 2
    heads: int = 4
    width: int = 256
    train_steps: int = 100
    sample_steps: int = 10
    prediction: str = "epsilon"  # epsilon | sample (see above)
    # Per-dim divisor of the actions the network learns and samples (workers.policies.data.action_scale, set
    # by `pcd train` from the demos); None: actions as the controller takes them (checkpoints from before it).
    action_scale: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "cameras", check_cameras(self.cameras))
        if self.action_scale is not None:
            object.__setattr__(self, "action_scale", check_action_scale(self.action_scale, self.action_dim))
        for name, value in asdict(self).items():
            if name not in ("cameras", "encoder", "prediction", "action_scale") and value <= 0:
                raise ValueError(f"DiffusionPolicyConfig.{name} must be > 0, got {value!r}")
        if self.encoder not in ("cnn", "vit"):
            raise ValueError(f"DiffusionPolicyConfig.encoder must be cnn or vit, got {self.encoder!r}")
        if self.prediction not in PREDICTIONS:
            raise ValueError(f"DiffusionPolicyConfig.prediction must be epsilon or sample, got {self.prediction!r}")
        if self.encoder == "vit" and self.image_size % self.patch_size:
            raise ValueError(f"image_size {self.image_size} is not a multiple of patch_size {self.patch_size}")
        if self.sample_steps > self.train_steps:
            raise ValueError("sample_steps must not exceed train_steps")

    def to_dict(self) -> dict:
        return asdict(self)
