"""Configuration of the in-house diffusion policy (Octo-style: a denoising head over an action chunk)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from workers.policies.cameras import check_cameras


@dataclass(frozen=True)
class DiffusionPolicyConfig:
    """DDPM training with ``train_steps`` noise levels (cosine schedule); DDIM sampling (eta = 0)
    in ``sample_steps`` steps. Raise ``sample_steps`` for smoother samples, lower it for speed."""

    image_size: int = 128
    horizon: int = 4
    action_dim: int = 7
    proprio_dim: int = 5
    vocab_size: int = 1024
    max_words: int = 16
    cameras: tuple[str, ...] = ("base_camera",)  # the views it sees; more than one = multi-view
    channels: int = 32
    keypoints: int = 32
    width: int = 256
    train_steps: int = 100
    sample_steps: int = 10

    def __post_init__(self) -> None:
        object.__setattr__(self, "cameras", check_cameras(self.cameras))
        for name, value in asdict(self).items():
            if name != "cameras" and value <= 0:
                raise ValueError(f"DiffusionPolicyConfig.{name} must be > 0, got {value!r}")
        if self.sample_steps > self.train_steps:
            raise ValueError("sample_steps must not exceed train_steps")

    def to_dict(self) -> dict:
        return asdict(self)
