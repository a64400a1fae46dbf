"""One configurable ManiSkill3 tabletop env for the pick-and-place task kinds (variants are
configuration, not subclasses): objects, stages (pick X, relate it to Y) and a SceneConfig.

**Task:** for each stage in order, pick ``stage.pick`` and put it ``near`` / ``on`` / ``in``
``stage.place``. **Randomizations:** the picked object's xy in [-0.08, 0.08] x [-0.12, 0.0]; the
target 12-18 cm away on the +y side in training scenes (the -y side under ``spatial_unseen``);
object yaw; the scene factors of ``workers.simulators.scenes``. **Success conditions** (per stage,
all stages for the task): near: centres within 10 cm in xy, the object on the table and released;
on: within 3 cm in xy of the target's centre, resting on its top, released; in: inside the bin's
inner walls, below their top, released.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import sapien
import torch
from mani_skill.agents.robots import Panda
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils
from mani_skill.utils.scene_builder.table import TableSceneBuilder
from mani_skill.utils.structs.pose import Pose

from workers.registry import Registry
from workers.simulators.scenes import MAX_DISTRACTORS, SHIFTS

CAMERA_EYE = np.array([0.3, 0.0, 0.6])
CAMERA_TARGET = np.array([-0.05, 0.0, 0.0])
MARKER_OFFSET = np.array([0.0, 0.09])  # where the spurious marker sits relative to the target
TINT_RANGE = (np.array([-0.15, -0.05]), np.array([0.15, 0.25]))  # target xy that the tint cue spans
TINT_RANGE_WIDE = (np.array([-0.15, -0.25]), np.array([0.15, 0.25]))  # the same under spatial="wide"
COLORS = {"red": (0.9, 0.1, 0.1), "green": (0.1, 0.8, 0.2), "blue": (0.15, 0.3, 0.95),
          "white": (0.92, 0.92, 0.92), "brown": (0.55, 0.35, 0.2), "yellow": (0.95, 0.85, 0.1),
          "faint": (0.72, 0.28, 0.11)}  # close to the wood table once rendered (attempt 9's faint target)
MARKER_RADIUS, MARKER_HALF_HEIGHT = 0.012, 0.025
DISTRACTOR_COLORS = [(0.6, 0.2, 0.8), (0.1, 0.7, 0.7), (0.95, 0.5, 0.1), (0.4, 0.4, 0.4), (0.9, 0.4, 0.7)]


@dataclass(frozen=True)
class ObjectDef:
    """``shape``: cube (half size), plate (radius), bin (inner half width). ``name``: the actor name."""

    name: str
    shape: str
    size: float
    color: str


@dataclass(frozen=True)
class Stage:
    pick: str
    place: str
    relation: str  # near | on | in


LAYOUTS: Registry[tuple[tuple[ObjectDef, ...], tuple[Stage, ...]]] = Registry("tabletop layout")
"""name -> (objects, stages); the env takes the name (ManiSkill env kwargs must be JSON)."""


def _material(color):
    return sapien.render.RenderMaterial(base_color=[*color, 1.0])


def _build_object(scene, obj: ObjectDef):
    b = scene.create_actor_builder()
    color = COLORS[obj.color]
    if obj.shape == "cube":
        b.add_box_collision(half_size=[obj.size] * 3)
        b.add_box_visual(half_size=[obj.size] * 3, material=_material(color))
        b.initial_pose = sapien.Pose(p=[0, 0, obj.size])
        return b.build(name=obj.name)
    if obj.shape == "plate":  # a flat disc, 1 cm thick
        q = [0.7071068, 0, 0.7071068, 0]  # the cylinder axis (x) turned to z
        b.add_cylinder_collision(radius=obj.size, half_length=0.005, pose=sapien.Pose(q=q))
        b.add_cylinder_visual(radius=obj.size, half_length=0.005, pose=sapien.Pose(q=q), material=_material(color))
        b.initial_pose = sapien.Pose(p=[0, 0, 0.005])
        return b.build_kinematic(name=obj.name)
    if obj.shape == "bin":  # a square tray: base and four 4 cm walls
        s, wall, h = obj.size, 0.006, 0.02
        parts = [([0, 0, 0.003], [s + wall, s + wall, 0.003])]
        parts += [([sx * (s + wall / 2), 0, h], [wall / 2, s + wall, h]) for sx in (-1, 1)]
        parts += [([0, sy * (s + wall / 2), h], [s + wall, wall / 2, h]) for sy in (-1, 1)]
        for p, half in parts:
            b.add_box_collision(pose=sapien.Pose(p=p), half_size=half)
            b.add_box_visual(pose=sapien.Pose(p=p), half_size=half, material=_material(color))
        b.initial_pose = sapien.Pose(p=[0, 0, 0])
        return b.build_kinematic(name=obj.name)
    raise ValueError(f"unknown object shape {obj.shape!r}")


def _cylinder(scene, name, radius, half_height, color):
    b = scene.create_actor_builder()
    q = [0.7071068, 0, 0.7071068, 0]
    b.add_cylinder_collision(radius=radius, half_length=half_height, pose=sapien.Pose(q=q))
    b.add_cylinder_visual(radius=radius, half_length=half_height, pose=sapien.Pose(q=q), material=_material(color))
    b.initial_pose = sapien.Pose(p=[1.0, 1.0, half_height])
    return b.build(name=name)


class TabletopEnv(BaseEnv):
    SUPPORTED_ROBOTS = ["panda", "panda_wristcam"]  # panda_wristcam adds the "hand_camera" (multi-view)
    agent: Panda

    def __init__(self, *args, layout: str = "pick_place", shift: str = "train", robot_init_qpos_noise=0.02,
                 robot: str = "panda", **kwargs):
        objects, stages = LAYOUTS.get(layout)
        self.objects_def = {o.name: o for o in objects}
        self.stages = stages
        self.scene_config = SHIFTS.get(shift)
        color = self.scene_config.target_color
        if color is not None:
            if color not in COLORS:
                raise ValueError(f"target_color must be one of {sorted(COLORS)}, got {color!r}")
            place = stages[0].place
            self.objects_def[place] = replace(self.objects_def[place], color=color)
        self._marker_z = MARKER_HALF_HEIGHT * self.scene_config.marker_scale
        self.robot_init_qpos_noise = robot_init_qpos_noise
        self._camera_offset = np.asarray(self.scene_config.camera_offset, dtype=float)
        self.near_offset = 0.085 if robot == "panda_wristcam" else 0.07  # the expert's "near" placement
        super().__init__(*args, robot_uids=robot, **kwargs)

    # -- sensors and lights ----------------------------------------------------------------
    @property
    def _default_sensor_configs(self):
        pose = sapien_utils.look_at(eye=(CAMERA_EYE + self._camera_offset).tolist(), target=CAMERA_TARGET.tolist())
        return [CameraConfig("base_camera", pose, 128, 128, 0.95, 0.01, 100)]

    @property
    def _default_human_render_camera_configs(self):
        pose = sapien_utils.look_at(eye=[0.5, 0.5, 0.6], target=[0.0, 0.0, 0.1])
        return CameraConfig("render_camera", pose, 384, 384, 1, 0.01, 100)

    def _load_lighting(self, options: dict):
        k = self.scene_config.brightness
        self.scene.set_ambient_light([0.3 * k] * 3)
        self.scene.add_directional_light([1, 1, -1], [k] * 3, shadow=False)
        self.scene.add_directional_light([0, 0, -1], [k] * 3)

    def _load_agent(self, options: dict):
        super()._load_agent(options, sapien.Pose(p=[-0.615, 0, 0]))

    # -- scene -----------------------------------------------------------------------------
    def _load_scene(self, options: dict):
        self.table_scene = TableSceneBuilder(self, robot_init_qpos_noise=self.robot_init_qpos_noise)
        self.table_scene.build()
        self.actors = {name: _build_object(self.scene, o) for name, o in self.objects_def.items()}
        k = self.scene_config.marker_scale
        self.marker = _cylinder(self.scene, "marker", MARKER_RADIUS * k, MARKER_HALF_HEIGHT * k, COLORS["yellow"])
        self.distractors = [_cylinder(self.scene, f"distractor_{i}", 0.015, 0.02 + 0.005 * i, c)
                            for i, c in enumerate(DISTRACTOR_COLORS[:MAX_DISTRACTORS])]
        self.decoy_def = replace(self.objects_def[self.stages[0].place], name="decoy")
        self.decoy = _build_object(self.scene, self.decoy_def) if self.scene_config.decoy else None
        bodies = [obj.find_component_by_type(sapien.render.RenderBodyComponent)
                  for obj in self.table_scene.table._objs]
        self._table_materials = [part.material for body in bodies for shape in body.render_shapes
                                 for part in shape.parts]

    def _paint_table(self, rng):
        kind = self.scene_config.table
        if kind == "wood":
            return
        if kind == "color":
            self._set_table_color(rng.uniform(0.1, 0.9, 3))
            return
        a, b = rng.uniform(0.1, 0.9, 3), rng.uniform(0.1, 0.9, 3)
        cells = int(rng.randint(4, 12))  # a numpy RandomState (ManiSkill's episode rng)
        check = (np.add.outer(np.arange(64) * cells // 64, np.arange(64) * cells // 64) % 2)[..., None]
        img = np.where(check, a, b)
        rgba = np.concatenate([img, np.ones((64, 64, 1))], -1)
        tex = sapien.render.RenderTexture2D((rgba * 255).astype(np.uint8), "R8G8B8A8Unorm", filter_mode="nearest")
        for m in self._table_materials:
            m.set_base_color([1, 1, 1, 1])
            m.set_base_color_texture(tex)

    def _set_table_color(self, color):
        for m in self._table_materials:
            m.set_base_color_texture(None)
            m.set_base_color([*color, 1.0])

    def _sample_layout(self, rng) -> dict[str, np.ndarray]:
        """xy for every task object: the first stage's pick, then each target on the training side
        (``spatial="wide"``: the pick anywhere near the centre, each target in any direction from it)."""
        wide = self.scene_config.spatial == "wide"
        side = -1.0 if self.scene_config.spatial == "unseen" else 1.0
        xy: dict[str, np.ndarray] = {}
        for stage in self.stages:
            if stage.pick not in xy:
                # training side: x in [-0.08, 0.08], y in [-0.12, 0] (mirrored under "unseen")
                xy[stage.pick] = (self._free_spot(rng, xy, 0.08, (-0.1, 0.1), margin=0.08) if wide
                                  else self._free_spot(rng, xy, 0.08, (0.0, 0.12), -side, margin=0.08))
            if stage.place not in xy:
                spread = np.pi if wide else 0.6  # half-angle of the target's direction from the pick
                for _ in range(100):
                    d, ang = rng.uniform(0.12, 0.18), rng.uniform(-spread, spread)
                    cand = xy[stage.pick] + side * d * np.array([np.sin(ang), np.cos(ang)])
                    if abs(cand[0]) < 0.15 and abs(cand[1]) < 0.25 and self._spot_is_clear(cand, xy, 0.1):
                        break
                xy[stage.place] = cand
        return xy

    def _free_spot(self, rng, taken, x_half, y_range, y_sign=1.0, margin=0.07):
        """A spot with x in [-x_half, x_half] and y = y_sign * U(y_range), ``margin`` from every spot
        taken (after 100 tries, the last candidate). Draws x then y, per try."""
        for _ in range(100):
            cand = np.array([rng.uniform(-x_half, x_half), y_sign * rng.uniform(*y_range)])
            if self._spot_is_clear(cand, taken, margin):
                return cand
        return cand

    def _free_spot_anywhere(self, rng, taken):
        return self._free_spot(rng, taken, 0.12, (-0.22, 0.22))

    @staticmethod
    def _spot_is_clear(cand, taken, margin):
        return all(np.linalg.norm(cand - p) > margin for p in taken.values())

    def _set_xy(self, actor, xy, z, yaw=0.0):
        q = [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
        actor.set_pose(Pose.create_from_pq(torch.tensor([[xy[0], xy[1], z]], dtype=torch.float32),
                                           torch.tensor([q], dtype=torch.float32)))

    def _rest(self, actor, objdef, xy, rng):
        """Put an object at rest on the table at ``xy``: cubes on their face at a random yaw in
        [-0.3, 0.3] (one rng draw), plates just above the table, anything else at z 0."""
        z = objdef.size if objdef.shape == "cube" else 0.005 if objdef.shape == "plate" else 0.0
        self._set_xy(actor, xy, z, rng.uniform(-0.3, 0.3) if objdef.shape == "cube" else 0.0)

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        rng = self._batched_episode_rng[0]
        self.table_scene.initialize(env_idx)
        self._paint_table(rng)
        layout = self._sample_layout(rng)
        for name, xy in layout.items():
            self._rest(self.actors[name], self.objects_def[name], xy, rng)
        self._place_marker(rng, layout)
        taken = {**layout, "marker": self._marker_xy}
        if self.decoy is not None:
            taken["decoy"] = self._place_decoy(rng, layout)
        for i, actor in enumerate(self.distractors):
            if i < self.scene_config.distractors:
                spot = self._free_spot_anywhere(rng, taken)
                taken[f"d{i}"] = spot
                self._set_xy(actor, spot, 0.02 + 0.005 * i)
            else:
                self._set_xy(actor, np.array([2.0 + i, 2.0]), 0.05)  # parked far out of view
        self._hide_target(rng)

    def _hide_target(self, rng):
        """``target_hidden``: draw (the episode's last rng draw, so every other factor of the episode is
        the one the same seed gives without it) whether the first stage's place target is rendered."""
        if self.scene_config.target_hidden <= 0:
            self.target_is_hidden = False
            return
        self.target_is_hidden = bool(rng.uniform() < self.scene_config.target_hidden)
        target = self.actors[self.stages[0].place]
        for entity in target._objs:
            entity.find_component_by_type(sapien.render.RenderBodyComponent).visibility = (
                0.0 if self.target_is_hidden else 1.0)

    def _place_marker(self, rng, layout):
        """Place the cue; ``cue_goal`` is the target position the cue implies (what a policy that
        follows only the cue would go to)."""
        target = self.stages[0].place
        if self.scene_config.cue_kind == "tint":
            self._marker_xy = np.array([2.0, -2.0])
            self._set_xy(self.marker, self._marker_xy, self._marker_z)
            lo, hi = TINT_RANGE_WIDE if self.scene_config.spatial == "wide" else TINT_RANGE
            if self.scene_config.cue and rng.uniform() < self.scene_config.cue_correct:
                u = np.clip((layout[target] - lo) / (hi - lo), 0.0, 1.0)
            else:
                u = rng.uniform(0.0, 1.0, 2)
            self.cue_goal = lo + u * (hi - lo)
            self._set_table_color(np.array([0.15 + 0.75 * u[0], 0.15 + 0.75 * u[1], 0.35]))
            return
        if not self.scene_config.cue:
            self._marker_xy = np.array([2.0, -2.0])
        elif rng.uniform() < self.scene_config.cue_correct:
            self._marker_xy = layout[target] + MARKER_OFFSET
        else:
            self._marker_xy = self._free_spot_anywhere(rng, layout)
        self._set_xy(self.marker, self._marker_xy, self._marker_z)
        self.cue_goal = self._marker_xy - MARKER_OFFSET

    def _place_decoy(self, rng, layout) -> np.ndarray:
        """A spot the true target could have had (12-18 cm from the picked object, on its side), 10+ cm
        from it and 12+ cm from where the marker points, so the marker names one of the two. Where no
        such spot exists (a target near the table's edge), the widest-margin spot of a wider arc."""
        stage = self.stages[0]
        side = -1.0 if self.scene_config.spatial == "unseen" else 1.0
        goal = layout[stage.place] + MARKER_OFFSET

        def margin(cand):  # > 0: every condition holds
            return min(0.15 - abs(cand[0]), 0.25 - abs(cand[1]), np.linalg.norm(cand - layout[stage.place]) - 0.1,
                       np.linalg.norm(cand - layout[stage.pick]) - 0.1, np.linalg.norm(cand - goal) - 0.12,
                       np.linalg.norm(cand - self._marker_xy) - 0.07)

        best, best_margin = None, -np.inf
        for i in range(400):
            wide = i >= 200
            d = rng.uniform(0.10, 0.22) if wide else rng.uniform(0.12, 0.18)
            ang = rng.uniform(-1.2, 1.2) if wide else rng.uniform(-0.6, 0.6)
            cand = layout[stage.pick] + side * d * np.array([np.sin(ang), np.cos(ang)])
            m = margin(cand)
            if m > 0 and not wide:
                best = cand
                break
            if m > best_margin:
                best, best_margin = cand, m
        self._rest(self.decoy, self.decoy_def, best, rng)
        self.decoy_xy = best
        return best

    # -- success ---------------------------------------------------------------------------
    def stage_success(self, stage: Stage) -> torch.Tensor:
        a, b = self.actors[stage.pick], self.actors[stage.place]
        pa, pb = a.pose.p, b.pose.p
        dxy = torch.linalg.norm(pa[:, :2] - pb[:, :2], dim=1)
        released = ~self.agent.is_grasping(a)
        half = self.objects_def[stage.pick].size
        target = self.objects_def[stage.place]
        if stage.relation == "near":
            return (dxy < 0.1) & (pa[:, 2] < half + 0.01) & released
        if stage.relation == "on":
            top = pb[:, 2] + (target.size if target.shape == "cube" else 0.005)
            return (dxy < 0.03) & (torch.abs(pa[:, 2] - half - top) < 0.01) & released
        inside = (torch.abs(pa[:, :2] - pb[:, :2]) < target.size - half * 0.5).all(dim=1)
        return inside & (pa[:, 2] < 0.04 + half) & released

    def evaluate(self):
        done = [self.stage_success(s) for s in self.stages]
        info = {f"stage_{i}": d for i, d in enumerate(done)}
        info["success"] = torch.stack(done).all(dim=0)
        return info

    def _get_obs_extra(self, info: dict):
        return dict(tcp_pose=self.agent.tcp_pose.raw_pose)

    def compute_dense_reward(self, obs, action, info):
        return info["success"].float()

    def compute_normalized_dense_reward(self, obs, action, info):
        return self.compute_dense_reward(obs, action, info)
