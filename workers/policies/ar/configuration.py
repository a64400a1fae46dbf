"""Configuration of the in-house autoregressive action-token policy (OpenVLA-style)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from workers.policies.cameras import check_cameras


@dataclass(frozen=True)
class ARPolicyConfig:
    """7 action dims x 256 uniform bins over [-1, 1], decoded dim by dim.

    Raise ``channels`` or ``width`` if the policy underfits; ``keypoints`` is the number of
    spatial-softmax feature maps (each gives an x, y image coordinate).
    """

    image_size: int = 128
    num_dims: int = 7
    num_bins: int = 256
    proprio_dim: int = 5
    vocab_size: int = 1024
    max_words: int = 16
    cameras: tuple[str, ...] = ("base_camera",)  # the views it sees; more than one = multi-view
    channels: int = 32
    keypoints: int = 32
    width: int = 256

    def __post_init__(self) -> None:
        object.__setattr__(self, "cameras", check_cameras(self.cameras))
        for name in ("image_size", "num_dims", "num_bins", "proprio_dim", "vocab_size", "channels",
                     "keypoints", "width"):
            if getattr(self, name) <= 0:
                raise ValueError(f"ARPolicyConfig.{name} must be > 0, got {getattr(self, name)!r}")

    def to_dict(self) -> dict:
        return asdict(self)
