"""The simulator contract: reset(seed) -> obs, step(action) -> (obs, success, done)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


@dataclass
class Observation:
    """What one control step sees.

    ``images``: camera name -> uint8 [H, W, 3]. ``proprio``: the robot's own state (never object poses).
    ``segmentation``: camera name -> int [H, W] simulator ids; for oracle maskers and mask scoring only,
    never given to a policy. ``object_ids``: task-object name -> segmentation ids.
    ``robot_ids``: segmentation ids of the robot's links (the robot is never masked).
    ``history``: the policy's earlier views, oldest first, for a policy that reads a window of observations
    (a LeRobot Diffusion Policy's ``n_obs_steps``); the rollout fills it, a masked observation's with the masked
    frames, so the two histories stay apart.
    """

    images: dict[str, np.ndarray]
    proprio: np.ndarray
    step: int
    segmentation: dict[str, np.ndarray] = field(default_factory=dict)
    object_ids: dict[str, tuple[int, ...]] = field(default_factory=dict)
    robot_ids: tuple[int, ...] = ()
    history: tuple[Observation, ...] = ()

    def with_images(self, images: dict[str, np.ndarray]) -> Observation:
        return Observation(images=images, proprio=self.proprio, step=self.step,
                           segmentation=self.segmentation, object_ids=self.object_ids,
                           robot_ids=self.robot_ids, history=self.history)

    def with_history(self, history: tuple[Observation, ...]) -> Observation:
        return Observation(images=self.images, proprio=self.proprio, step=self.step,
                           segmentation=self.segmentation, object_ids=self.object_ids,
                           robot_ids=self.robot_ids, history=tuple(history))

    def window(self, size: int) -> list[Observation]:
        """The last ``size`` views, oldest first, this one last; where the history is shorter (an episode's first
        steps) its oldest view repeats, as LeRobot fills its observation queue at an episode's start."""
        views = [*self.history, self][-size:]
        return [views[0]] * (size - len(views)) + views


def policy_view(obs: Observation, size: int) -> Observation:
    """The observation as a policy with ``size`` x ``size`` input sees it: every camera's frame resized with
    area averaging (OpenCV's INTER_AREA, the antialiased choice for shrinking; a 640x480 SIMPLER frame is
    squashed to the square, as Octo's and OpenVLA's image preprocessing does)."""
    import cv2  # lazy: OpenCV only where images are resized or drawn

    return obs.with_images({c: cv2.resize(im, (size, size), interpolation=cv2.INTER_AREA)
                            for c, im in obs.images.items()})


class Simulator(Protocol):
    """``policy_size`` (optional): the policy's input size where frames are rendered larger (None: as
    rendered); the masker works on the frames as rendered, the policy on ``policy_view``."""

    instruction: str
    task_objects: tuple[str, ...]
    max_steps: int

    def reset(self, seed: int) -> Observation: ...

    def step(self, action: np.ndarray) -> tuple[Observation, bool, bool]: ...

    def close(self) -> None: ...
