"""PCD decoding core: token contrast (autoregressive) and KDE-PM (diffusion / flow)."""

from workers.pcd.config import ARM_DIMS, KDEConfig, TokenContrastConfig
from workers.pcd.kde import base_action, decode_samples
from workers.pcd.tokens import decode_autoregressive, decode_tokens

__all__ = ["ARM_DIMS", "KDEConfig", "TokenContrastConfig", "base_action", "decode_autoregressive",
           "decode_samples", "decode_tokens"]
