"""The synthetic control: a policy whose reliance on the object and on the cue is set by hand.

It sees what every policy sees (the camera image, the instruction, proprioception; never object poses
from the simulator) and reasons like the scripted expert with two beliefs about where the place target is:

- **object-implied**: where the weight-free colour detector (``workers.maskers.annotators.color_mask``)
  finds the place target in the image, mapped to the table plane through the camera's intrinsics and
  extrinsics (config fields: the tabletop's base camera);
- **cue-implied**: where the yellow marker is, less the training scenes' offset (target = marker - 9 cm in y).

Per step it computes the expert's controller action toward each, ``a_o`` and ``a_c`` (the pick phase uses
the detected red cube for both), and its action distribution per dim is the mixture

    pi_o * N(a_o, sigma^2) + pi_c * N(a_c, sigma^2),  pi_o = 1 - pi_c.

A belief whose object is not detected (masked out, occluded) becomes a broad prior
N(prior_mean, prior_std^2) over every dim.

- ``control_token``: the mixture's density at the centres of 256 uniform bins per dim, normalised (the token contract:
  ``session`` / ``action_distribution``; dims are independent, so the prefix changes nothing);
- ``control_sample``: N draws from the mixture (``sample_actions``; seeded, the same draws for the
  original and the masked image), so KDE-PM decodes it.

A checkpoint is a ``config.json`` (``{"family": "control_token", "config": {...}}``) and no weights:
``scripts/write_control_checkpoints.py`` writes the shipped ones.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from workers.maskers.annotators import color_mask
from workers.policies.base import CONFIG_FILE, CheckpointError, config_from_dict
from workers.policies.families import CONTROL_FAMILIES as FAMILIES
from workers.simulators.base import Observation

NUM_DIMS, NUM_BINS = 7, 256


@dataclass(frozen=True)
class ControlConfig:
    pi_cue: float = 0.6  # pi_c: the cue-implied belief's weight
    sigma: float = 0.05  # each belief's spread per dim
    prior_mean: float = 0.0  # the broad prior that replaces a belief whose object is not seen
    prior_std: float = 0.6
    camera: str = "base_camera"
    eye: tuple[float, float, float] = (0.3, 0.0, 0.6)  # the tabletop base camera (tasks/tabletop.py)
    look_at: tuple[float, float, float] = (-0.05, 0.0, 0.0)
    fovy: float = 0.95
    stage_steps: int = 50  # the expert's time-indexed phases (tasks/tabletop_tasks.py)
    max_steps: int = 60  # proprio[-1] = t / max_steps
    cue_offset: tuple[float, float] = (0.0, 0.09)  # the training scenes' marker - target
    marker_height: float = 0.025  # the marker's centre above the table
    near_offset: float = 0.07  # "near": the expert releases this far from the target, toward the robot
    # noun -> (colour word, centre height above the table, half height, fewest pixels of a blob, least share
    # of its bounding box it fills): what the detector looks for. The plate's floors keep the white parts of
    # the robot's hand (thin, irregular) from passing for a plate, above all once the real one is masked out.
    objects: dict = field(default_factory=lambda: {
        "red cube": ["red", 0.02, 0.02, 1, 0.0], "green cube": ["green", 0.025, 0.025, 1, 0.0],
        "blue cube": ["blue", 0.02, 0.02, 1, 0.0], "white plate": ["white", 0.005, 0.005, 150, 0.65]})

    def __post_init__(self) -> None:
        if not 0 <= self.pi_cue <= 1:
            raise ValueError(f"pi_cue must lie in [0, 1], got {self.pi_cue}")
        if self.sigma <= 0 or self.prior_std <= 0:
            raise ValueError("sigma and prior_std must be > 0")


def parse_instruction(instruction: str, nouns) -> tuple[str, str, str]:
    """(pick noun, place noun, relation) of "move the X near the Y" / "put the X on the Y"."""
    found = sorted((m.start(), n) for n in nouns for m in re.finditer(re.escape(n), instruction))
    relation = next((r for r in ("near", "on", "in") if f" {r} " in f" {instruction} "), None)
    if len(found) < 2 or relation is None:
        raise ValueError(f"the control policy reads 'X near/on/in the Y' with X, Y among {sorted(nouns)}; "
                         f"got {instruction!r}")
    return found[0][1], found[1][1], relation


class Camera:
    """Pixel -> table-plane point for a look-at pinhole camera (OpenCV pixel convention)."""

    def __init__(self, eye, look_at, fovy: float, size: int):
        self.eye = np.asarray(eye, float)
        f = np.asarray(look_at, float) - self.eye
        self.forward = f / np.linalg.norm(f)
        left = np.cross([0.0, 0.0, 1.0], self.forward)
        self.left = left / np.linalg.norm(left)
        self.up = np.cross(self.forward, self.left)
        self.focal, self.centre = (size / 2) / math.tan(fovy / 2), size / 2

    def to_plane(self, u: float, v: float, z: float) -> np.ndarray:
        """The point at height ``z`` seen at pixel (u, v) (column, row; pixel centres at +0.5)."""
        ray = self.forward + (self.centre - u) / self.focal * self.left + (self.centre - v) / self.focal * self.up
        return self.eye + ray * (z - self.eye[2]) / ray[2]


class ControlPolicy:
    """Perception and the two beliefs; the token and sample versions below expose them."""

    family = "control"

    def __init__(self, cfg: ControlConfig):
        self.cfg = cfg
        self._cameras: dict[int, Camera] = {}  # image size -> the camera's geometry (built once)

    @classmethod
    def from_checkpoint(cls, directory: str | Path):
        path = Path(directory) / CONFIG_FILE
        if not path.is_file():
            raise CheckpointError(f"checkpoint {directory}: missing {CONFIG_FILE} (a control checkpoint is only that)")
        meta = json.loads(path.read_text())
        if meta.get("family") != cls.family:
            raise CheckpointError(f"checkpoint {directory} is for policy family {meta.get('family')!r}, "
                                  f"not {cls.family!r}")
        try:
            return cls(config_from_dict(ControlConfig, meta.get("config", {})))
        except (TypeError, ValueError) as err:
            raise CheckpointError(f"checkpoint {directory}: {err}") from err

    def locate(self, image: np.ndarray, noun: str) -> np.ndarray | None:
        """The table-plane xyz of the largest blob of ``noun``'s colour, or None when none is seen."""
        import cv2  # lazy: OpenCV only where images are resized or drawn


        color, z, _, least, fill = self.cfg.objects.get(noun, ("yellow", self.cfg.marker_height, 0.0, 1, 0.0))
        m = cv2.morphologyEx(color_mask(image, color).astype(np.uint8), cv2.MORPH_OPEN, np.ones((2, 2), np.uint8))
        n, _, stats, centroids = cv2.connectedComponentsWithStats(m)
        area = stats[1:, cv2.CC_STAT_AREA]
        fits = (area >= least) & (area >= fill * stats[1:, cv2.CC_STAT_WIDTH] * stats[1:, cv2.CC_STAT_HEIGHT])
        if not fits.any():
            return None
        i = 1 + int(np.argmax(np.where(fits, area, -1)))
        size = image.shape[0]
        if size not in self._cameras:
            self._cameras[size] = Camera(self.cfg.eye, self.cfg.look_at, self.cfg.fovy, size)
        return self._cameras[size].to_plane(centroids[i][0] + 0.5, centroids[i][1] + 0.5, z)

    def place_point(self, target: np.ndarray, pick: str, place: str, relation: str) -> np.ndarray:
        half = self.cfg.objects[pick][2]
        point = np.array(target, float)
        if relation == "near":
            point[0] -= self.cfg.near_offset
            point[2] = half + 0.01
        else:
            point[2] = self.cfg.objects[place][1] + self.cfg.objects[place][2] + half + 0.012
        return point

    def beliefs(self, obs: Observation, instruction: str) -> list[tuple[float, np.ndarray | None]]:
        """[(pi_o, a_o), (pi_c, a_c)]; an action is None where its object is not seen (the prior then)."""
        from workers.simulators.tasks.tabletop_tasks import expert_action  # lazy: the tabletop tasks import ManiSkill

        pick, place, relation = parse_instruction(instruction, self.cfg.objects)
        image = obs.images[self.cfg.camera]
        t = int(round(float(obs.proprio[-1]) * self.cfg.max_steps))
        tau, tcp = t % self.cfg.stage_steps, np.asarray(obs.proprio[:3], float)
        cube = self.locate(image, pick)
        target = self.locate(image, place)
        marker = self.locate(image, "marker")
        cue = None if marker is None else np.array([*(marker[:2] - np.asarray(self.cfg.cue_offset)), 0.0])

        def act(goal):
            # Only the hover (tau < 8) reads the cube and only the carry (27 <= tau < 37) the place: the
            # phases in between and after hold the TCP's xy, as the gripper and the held cube then hide
            # what is under them (a half-hidden object's centroid moves, a hidden one is not seen).
            carry = 27 <= tau < 37
            if (tau < 8 and cube is None) or (carry and goal is None):
                return None
            obj = cube if tau < 8 else np.array([tcp[0], tcp[1], self.cfg.objects[pick][1]])
            place_at = self.place_point(goal if carry else np.array([tcp[0], tcp[1], 0.0]), pick, place, relation)
            if not carry:
                place_at[:2] = tcp[:2]
            return expert_action(tau, tcp, obj, place_at, done=t >= self.cfg.stage_steps)

        return [(1.0 - self.cfg.pi_cue, act(target)), (self.cfg.pi_cue, act(cue))]

    def components(self, obs: Observation, instruction: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(weights [K], means [K, D], stds [K, D]) of the mixture, empty components dropped."""
        w, mu, sd = [], [], []
        for weight, action in self.beliefs(obs, instruction):
            if weight <= 0:
                continue
            w.append(weight)
            if action is None:
                mu.append(np.full(NUM_DIMS, self.cfg.prior_mean))
                sd.append(np.full(NUM_DIMS, self.cfg.prior_std))
            else:
                mu.append(action.astype(float))
                sd.append(np.full(NUM_DIMS, self.cfg.sigma))
        return np.array(w), np.array(mu), np.array(sd)


def bin_probs(weights: np.ndarray, means: np.ndarray, stds: np.ndarray, num_bins: int = NUM_BINS) -> np.ndarray:
    """[D, bins]: each dim's mixture density at the centres of 256 uniform bins of [-1, 1], normalised
    over the bins. A belief beyond the box loses the share of its mass that lies outside (it is not
    piled into the end bin: a clipped tail there would outweigh any belief inside the box)."""
    centres = -1 + (np.arange(num_bins) + 0.5) * 2 / num_bins
    z = (centres[None, None, :] - means[:, :, None]) / stds[:, :, None]
    density = np.einsum("k,kdb->db", weights, np.exp(-0.5 * z * z) / stds[:, :, None])
    return density / density.sum(-1, keepdims=True)


class ControlTokenPolicy(ControlPolicy):
    family = "control_token"
    num_dims, num_bins = NUM_DIMS, NUM_BINS
    row_instructions = True

    def action_distribution(self, obs_batch: list[Observation], instruction: str | list[str]) -> np.ndarray:
        instructions = [instruction] * len(obs_batch) if isinstance(instruction, str) else instruction
        return np.stack([bin_probs(*self.components(o, i)) for o, i in zip(obs_batch, instructions, strict=True)])

    def session(self, obs_batch: list[Observation], instruction: str | list[str]):
        """next_logits(prefix [B, d]) -> logits [B, bins] of dim d (independent of the prefix)."""
        logp = np.log(np.maximum(self.action_distribution(obs_batch, instruction), 1e-300))

        def next_logits(prefix: np.ndarray) -> np.ndarray:
            rows = np.arange(len(prefix)) % len(obs_batch)
            return logp[rows, prefix.shape[1]]

        return next_logits

    def tokens_to_action(self, tokens: np.ndarray) -> np.ndarray:
        return (-1 + (np.asarray(tokens) + 0.5) * 2 / self.num_bins).astype(np.float32)


class ControlSamplePolicy(ControlPolicy):
    family = "control_sample"

    def sample_actions(self, obs_batch: list[Observation], instruction: str, n: int, seed: int) -> np.ndarray:
        """[B, n, 1, D]: the same n seeded draws (component choice and noise) for every observation."""
        rng = np.random.default_rng(int(seed))
        u, z = rng.uniform(size=n), rng.standard_normal((n, NUM_DIMS))
        out = []
        for obs in obs_batch:
            w, mu, sd = self.components(obs, instruction)
            k = np.minimum(np.searchsorted(np.cumsum(w) / w.sum(), u, side="right"), len(w) - 1)
            out.append((mu[k] + sd[k] * z)[:, None, :])
        return np.stack(out).astype(np.float32)


def write_control_checkpoint(directory: str | Path, family: str, cfg: ControlConfig) -> None:
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {FAMILIES}, got {family!r}")
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    # the note's text is part of the checkpoint, so of its hash and every trial id of the control: kept as written
    body = {"family": family, "config": asdict(cfg), "note": "synthetic control (#26): a config and no weights"}
    (directory / CONFIG_FILE).write_text(json.dumps(body, indent=2, sort_keys=True) + "\n")
