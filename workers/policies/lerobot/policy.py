"""A LeRobot policy behind the sample contract. Runs in the LeRobot venv (it imports lerobot and its torch).

    policy = LeRobotPolicy.from_checkpoint("outputs/train/dp/checkpoints/last/pretrained_model")
    x = policy.sample_actions([obs, masked], "put the bowl on the plate", n=24, seed=7)   # [2, 24, T, D]

Everything model-specific is lerobot's own: the config (``PreTrainedConfig.from_pretrained``), the policy class
(``get_policy_class(type).from_pretrained``), and the normalisation (the checkpoint's saved pre- and
post-processor pipelines, ``make_pre_post_processors``). What this module adds is the sample contract:

- **Diffusion Policy**: each observation window (``obs.history`` + ``obs``, ``n_obs_steps`` views) is encoded
  once (``_prepare_global_conditioning``), its conditioning repeated n times, and all B * n noises run in one
  batched ``conditional_sample``, the same n noises for every row (paired samples; with DDIM, η = 0, a sample is
  a function of its noise, so the original and masked samples differ by their images alone). Each chunk is then
  sliced to the executed part, ``[n_obs_steps - 1, n_obs_steps - 1 + n_action_steps)``, as lerobot's
  ``generate_actions`` does, and unnormalised by the checkpoint's post-processor.
- **Flow-matching policies** (π0, π0.5, SmolVLA): ``predict_action_chunk`` on each observation repeated n times,
  with the paired noises passed in (their ``noise`` argument).
- **Deterministic policies** (ACT): one chunk per observation, repeated n times. They serve the base method
  only; the orchestrator refuses PCD for them (``workers.policies.lerobot.unsampled_reason``).

The authors' LeRobot port contrasts normalised actions; this contrasts them unnormalised. Per-dimension min-max
(or mean-std) normalisation is an affine map of each action element, and KDE-PM's pick is the same under one:
every sample and the bandwidth (a multiple of the samples' std) scale together, so each sample's density is
scaled by one constant and the argmax of p^(1+α) / p_masked^α does not move (tests/test_lerobot.py checks it).
Every element is decoded on its own, so the executed slice gets the picks the whole horizon would.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from lerobot.configs.policies import PreTrainedConfig
from lerobot.policies.factory import get_policy_class, make_pre_post_processors
from lerobot.utils.constants import OBS_IMAGES, OBS_STATE

from workers.policies.base import CheckpointError
from workers.policies.lerobot import FAMILY, SAMPLED_TYPES
from workers.simulators.base import Observation

IMAGE_PREFIX = "observation.images."


@dataclass(frozen=True)
class ServedConfig:
    """What the policy server reads of a policy (workers.remote.server.PolicyServer)."""

    cameras: tuple[str, ...]
    image_size: int
    proprio_dim: int
    horizon: int  # the executed chunk: n_action_steps
    action_dim: int


class LeRobotPolicy:
    family = FAMILY

    def __init__(self, policy, preprocessor, postprocessor, camera: str | None = None):
        self.policy, self.pre, self.post = policy.eval(), preprocessor, postprocessor
        config = policy.config
        self.type = config.type
        images = list(config.image_features)
        if len(images) != 1:
            raise CheckpointError(f"this LeRobot {self.type!r} policy reads {len(images)} cameras ({images}); the "
                                  "policy-server protocol carries one view per observation")
        self.image_key = images[0]
        _, height, width = config.image_features[self.image_key].shape
        if height != width:
            raise CheckpointError(f"{self.image_key} is {height}x{width}; the policy server takes square frames")
        if config.robot_state_feature is None:
            raise CheckpointError(f"this LeRobot {self.type!r} policy reads no {OBS_STATE}")
        self.observation_window = int(getattr(config, "n_obs_steps", 1) or 1)
        if self.observation_window > 1 and self.type != "diffusion":
            raise CheckpointError(f"a LeRobot {self.type!r} policy with n_obs_steps {self.observation_window}: only "
                                  "the Diffusion Policy's observation window is supported")
        self.n_action_steps = int(config.n_action_steps)
        # the view it is sent: its image feature's name (observation.images.<camera>), or the one asked for
        camera = camera or self.image_key.removeprefix(IMAGE_PREFIX)
        self.cfg = ServedConfig(cameras=(camera,), image_size=int(height),
                                proprio_dim=int(config.robot_state_feature.shape[0]), horizon=self.n_action_steps,
                                action_dim=int(config.action_feature.shape[0]))
        self.served_metadata = {"lerobot_type": self.type, "sampled": self.type in SAMPLED_TYPES}

    @classmethod
    def from_checkpoint(cls, directory: str | Path, camera: str | None = None) -> LeRobotPolicy:
        directory = str(directory)
        config = PreTrainedConfig.from_pretrained(directory)
        config.device = "cpu"
        policy = get_policy_class(config.type).from_pretrained(directory, config=config)
        pre, post = make_pre_post_processors(config, pretrained_path=directory,
                                             preprocessor_overrides={"device_processor": {"device": "cpu"}})
        return cls(policy, pre, post, camera)

    # -- the sample contract -------------------------------------------------------------------------
    @torch.no_grad()
    def sample_actions(self, obs_batch: list[Observation], instruction: str, n: int, seed: int) -> np.ndarray:
        """[B, n, n_action_steps, D] unnormalised actions; every observation gets the same n noises."""
        b, gen = len(obs_batch), torch.Generator().manual_seed(int(seed))
        batch = self._inputs(obs_batch, instruction)
        if self.type == "diffusion":
            x = self._diffusion(batch, b, n, gen)
        elif self.type in SAMPLED_TYPES:
            x = self._flow(batch, b, n, gen)
        else:
            x = self.policy.predict_action_chunk(batch).repeat_interleave(n, 0)
        x = self.post(x[:, :self.n_action_steps].contiguous())
        return x.reshape(b, n, *x.shape[1:]).float().numpy()

    def _inputs(self, obs_batch: list[Observation], instruction: str) -> dict:
        """The preprocessed batch: [B, n_obs_steps, ...] windows for the Diffusion Policy, [B, ...] otherwise."""
        window = self.observation_window
        views = [v for o in obs_batch for v in (o.window(window) if self.type == "diffusion" else [o])]
        camera = self.cfg.cameras[0]
        images = torch.from_numpy(np.stack([v.images[camera] for v in views])).permute(0, 3, 1, 2).float() / 255
        state = torch.from_numpy(np.stack([np.asarray(v.proprio, np.float32) for v in views]))
        batch = self.pre({self.image_key: images, OBS_STATE: state, "task": [instruction] * len(views)})
        if self.type != "diffusion":
            return batch
        b = len(obs_batch)
        return {OBS_STATE: batch[OBS_STATE].reshape(b, window, -1),
                OBS_IMAGES: batch[self.image_key].reshape(b, window, 1, *images.shape[1:])}  # one camera

    def _diffusion(self, batch: dict, b: int, n: int, gen: torch.Generator) -> torch.Tensor:
        model = self.policy.diffusion
        cond = model._prepare_global_conditioning(batch)  # noqa: SLF001 - lerobot's own encoder, once per image
        config = self.policy.config
        noise = torch.randn((n, config.horizon, config.action_feature.shape[0]), generator=gen).repeat(b, 1, 1)
        x = model.conditional_sample(b * n, global_cond=cond.repeat_interleave(n, 0), noise=noise, generator=gen)
        start = self.observation_window - 1
        return x[:, start:start + self.n_action_steps]

    def _flow(self, batch: dict, b: int, n: int, gen: torch.Generator) -> torch.Tensor:
        config = self.policy.config
        repeated = {k: v.repeat_interleave(n, 0) if isinstance(v, torch.Tensor) else v for k, v in batch.items()}
        noise = torch.randn((n, config.chunk_size, config.max_action_dim), generator=gen).repeat(b, 1, 1)
        return self.policy.predict_action_chunk(repeated, noise=noise)
