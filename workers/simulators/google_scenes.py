"""SIMPLER's Google-robot visual-matching scenes on ManiSkill3, written from what SIMPLER's ManiSkill2 code does
(docs/google.md: every number below and where it was read). Work in progress: the five scenes build, render
and judge success (tests/test_google.py); Pick Coke Can has a scripted expert (``pick_coke_can_expert``), the
other four none yet; none is registered as a project task (workers/simulators/tasks/), so no sweep reaches
them.

``GoogleSceneEnv`` holds what the five scenes share: the static robot (``google_robot.py``) at SIMPLER's pose,
3 Hz control over 513 Hz physics, the real photo behind the overhead camera (each env its own: ManiSkill keeps
the photos on the class), SIMPLER's lighting, objects built from the model database and dropped onto the table
to settle, and the table itself. The scanned stage is rarely at hand; where it is missing the table is a flat
static box whose top is at SIMPLER's table height (``stage`` says which, and every trial records it).
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import sapien
import torch
from mani_skill import ASSET_DIR
from mani_skill.envs.tasks.digital_twins.base_env import BaseDigitalTwinEnv
from mani_skill.utils import common, sapien_utils
from mani_skill.utils.registration import register_env
from mani_skill.utils.structs.pose import Pose
from mani_skill.utils.structs.types import SceneConfig, SimConfig
from scipy.spatial.transform import Rotation
from transforms3d.euler import euler2quat
from transforms3d.quaternions import quat2mat

from workers.simulators import google_robot

DATA = Path("tasks/simpler_google")
STAGE = DATA / "hab2_bench_assets/stages/google_pick_coke_can_1_v4.glb"
STAGE_OFFSET = (-1.6616, -3.0337, 0.0)  # the stage file's own offset, as SIMPLER places it
TABLE_HEIGHT = 0.87
# The stand-in table: a 4 cm slab under every placement of the table tasks (x -0.35..-0.12, y -0.02..0.42 and
# Move Near's centres) with a margin, ending at x = 0 so that it stays clear of the robot's base (x = 0.35); the
# scan's true extent is unknown here and the overlay hides the slab.
BOX_CENTRE, BOX_HALF = (-0.5, 0.2, TABLE_HEIGHT - 0.02), (0.5, 0.7, 0.02)
SETTLE_S = 0.5


def asset_root() -> Path:
    return Path(ASSET_DIR)


def model_db(name: str) -> dict:
    return json.loads((asset_root() / DATA / "custom" / name).read_text())


def model_files(model: str) -> tuple[Path, Path | None]:
    """A model's collision mesh and the visual ManiSkill would draw (textured.obj, .dae, .glb; None: none)."""
    folder = asset_root() / DATA / "custom" / "models" / model
    visual = next((folder / f"textured.{e}" for e in ("obj", "dae", "glb") if (folder / f"textured.{e}").exists()),
                  None)
    return folder / "collision.obj", visual


def rotvec_action(action):
    """An action [..., 7] whose elements 3:6 are a rotation vector, with those elements as the XYZ Euler angles of
    the same rotation (what ManiSkill3's PDEEPoseController reads)."""
    a = torch.as_tensor(action, dtype=torch.float32).clone()
    flat = a.reshape(-1, a.shape[-1])
    euler = Rotation.from_rotvec(flat[:, 3:6].double().numpy()).as_euler("XYZ")
    flat[:, 3:6] = torch.from_numpy(euler).to(flat.dtype)
    return flat.reshape(a.shape)


class GoogleSceneEnv(BaseDigitalTwinEnv):
    """The shared part of SIMPLER's Google-robot scenes (module docstring)."""

    SUPPORTED_ROBOTS = [a.uid for a in google_robot.AGENTS.values()]
    SUPPORTED_REWARD_MODES = ["sparse", "none"]  # SIMPLER's scenes reward success only
    overlay = ""  # the real photo, under real_inpainting/
    model_json = "info_pick_custom_v0.json"
    robot_xy, robot_yaw = (0.35, 0.20), 0.0
    light = "table"  # SIMPLER's default table-top lighting; "simple" for the drawers

    def __init__(self, *args, urdf_version: str | None = None, **kwargs):
        self.rgb_overlay_paths = {"overhead_camera": str(asset_root() / DATA / "real_inpainting" / self.overlay)}
        self._rgb_overlay_images = {}  # per env, not the class's dict (the Bridge scenes' fix)
        self.models = model_db(self.model_json)
        self.stage = "scanned" if (asset_root() / STAGE).exists() else "substitute"
        self.settled: dict[str, torch.Tensor] = {}
        super().__init__(*args, robot_uids=google_robot.agent_uid(urdf_version), **kwargs)

    @property
    def _default_sim_config(self):
        return SimConfig(sim_freq=513, control_freq=3)

    @property
    def _default_sensor_configs(self):
        return []  # the agent's overhead camera is the view

    def _load_agent(self, options: dict):
        super()._load_agent(options, sapien.Pose(p=[*self.robot_xy, google_robot.BASE_HEIGHT]))

    def step(self, action):
        """Actions as SIMPLER's: xyz delta, a rotation vector, the gripper. ManiSkill3's end-effector controller
        reads the rotation as XYZ Euler angles (ManiSkill2's, which SIMPLER's policies were evaluated on, as a
        rotation vector), so it gets the same rotation in its own convention."""
        return super().step(rotvec_action(action))

    def _load_lighting(self, options: dict):
        if self.light == "simple":
            self.scene.set_ambient_light([1.0, 1.0, 1.0])
            a = np.deg2rad(75)
            self.scene.add_directional_light([-np.cos(a), 0, -np.sin(a)], [1.0, 1.0, 1.0])
            return
        self.scene.set_ambient_light([0.3, 0.3, 0.3])
        self.scene.add_directional_light([0, 0, -1], [2.2, 2.2, 2.2], shadow=False)
        self.scene.add_directional_light([-1, -0.5, -1], [0.7, 0.7, 0.7])
        self.scene.add_directional_light([1, 1, -1], [0.7, 0.7, 0.7])

    def _robot_material(self) -> None:
        """SIMPLER's table scenes render the robot with specular 0.9 and roughness 0.3; the drawer scenes keep the
        description's own materials (SIMPLER's ``disable_bad_material``)."""
        if self.light == "table":
            for robot in self.agent.robot._objs:
                sapien_utils.set_articulation_render_material(robot, specular=0.9, roughness=0.3)

    def _load_table(self) -> None:
        builder = self.scene.create_actor_builder()
        if self.stage == "scanned":
            y_up = sapien.Pose(q=[0.707, 0.707, 0, 0])
            builder.add_nonconvex_collision_from_file(str(asset_root() / STAGE), pose=y_up)
            builder.add_visual_from_file(str(asset_root() / STAGE), pose=y_up)
            builder.initial_pose = sapien.Pose(p=[-v for v in STAGE_OFFSET])
        else:
            builder.add_box_collision(half_size=BOX_HALF)
            builder.add_box_visual(half_size=BOX_HALF,
                                   material=sapien.render.RenderMaterial(base_color=[0.5, 0.45, 0.4, 1.0]))
            builder.initial_pose = sapien.Pose(p=BOX_CENTRE)
        builder.build_static(name="arena")

    def _build_model(self, model: str, density: float | None = None):
        """An object of the model database: convex collision pieces, its visual, SIMPLER's friction (0.5),
        restitution 0 and damping 0.1."""
        collision, visual = model_files(model)
        if visual is None:
            raise FileNotFoundError(f"model '{model}' has no visual mesh under {collision.parent}: a scene never "
                                    "draws it silently (a stand-in model must be chosen and recorded)")
        info = self.models[model]
        scale = float(info.get("scales", [1.0])[0])
        builder = self.scene.create_actor_builder()
        material = sapien.pysapien.physx.PhysxMaterial(static_friction=0.5, dynamic_friction=0.5, restitution=0.0)
        builder.add_multiple_convex_collisions_from_file(str(collision), scale=[scale] * 3, material=material,
                                                         density=density or info.get("density", 1000))
        builder.add_visual_from_file(str(visual), scale=[scale] * 3)
        builder.initial_pose = sapien.Pose(p=[0, 0, TABLE_HEIGHT + 0.5])
        actor = builder.build(name=model)
        for body in actor._bodies:
            body.linear_damping, body.angular_damping = 0.1, 0.1
        return actor

    def _settle(self, seconds: float) -> None:
        for _ in range(int(self.sim_freq * seconds)):
            self.scene.step()

    def _drop(self, actors: dict, poses: dict[str, tuple]) -> None:
        """SIMPLER's drop: each object 0.5 m above its spot, its x and y rotations locked for 0.5 s, then free
        for 0.5 s, and 1.5 s more if anything still moves; the settled poses are the success rules' reference.
        The robot waits out of the way (10 m off) meanwhile."""
        self.agent.robot.set_pose(sapien.Pose(p=[-10, 0, 0]))
        for name, (xy, quat) in poses.items():
            actors[name].set_pose(Pose.create_from_pq(p=[*xy, TABLE_HEIGHT + 0.5], q=quat))
            actors[name].set_linear_velocity(torch.zeros(3))
            actors[name].set_angular_velocity(torch.zeros(3))
        locks = {name: a._bodies[0].locked_motion_axes for name, a in actors.items()}
        for a in actors.values():
            a._bodies[0].set_locked_motion_axes([False, False, False, True, True, False])
        self._settle(SETTLE_S)
        for name, a in actors.items():
            a._bodies[0].set_locked_motion_axes(locks[name])
            a.set_pose(a.pose)  # wakes it
            a.set_linear_velocity(torch.zeros(3))
            a.set_angular_velocity(torch.zeros(3))
        self._settle(SETTLE_S)
        moving = sum(float(torch.linalg.norm(a.linear_velocity)) for a in actors.values())
        turning = sum(float(torch.linalg.norm(a.angular_velocity)) for a in actors.values())
        if moving > 1e-3 or turning > 1e-2:
            self._settle(1.5)
        self.settled = {name: a.pose.p.clone() for name, a in actors.items()}

    def _place_robot(self) -> None:
        quat = euler2quat(0, 0, self.robot_yaw)  # the extra yaw on top of SIMPLER's base orientation (0, 0, 0, 1)
        base = (sapien.Pose(q=quat) * sapien.Pose(q=[0, 0, 0, 1])).q
        self.agent.robot.set_pose(sapien.Pose(p=[*self.robot_xy, google_robot.BASE_HEIGHT], q=base))
        self.agent.reset(init_qpos=torch.from_numpy(self.agent.rest_qpos)[None])


# SIMPLER's coke-can orientations (wxyz): lying and turned by pi about z ("horizontal"), standing, laid along y
CAN_ORIENTATIONS = {"horizontal": euler2quat(0, 0, np.pi), "standing": euler2quat(np.pi / 2, 0, 0),
                    "vertical": euler2quat(0, 0, np.pi / 2)}
CAN_GRID = [(x, y) for x in np.linspace(-0.35, -0.12, 5) for y in np.linspace(-0.02, 0.42, 5)]


# The scripted Pick Coke Can expert's phases: (height of the TCP above the can's centre (m), gripper action,
# min steps, max steps, distance at which the phase is done (None: it runs its min))
CAN_PHASES = ((0.12, 0.0, 4, 30, 0.015),  # hover, turning the fingers across the can's long axis
              (0.0, 0.0, 1, 25, 0.01),  # descend to the can's centre (standing: 2 cm above it)
              (0.0, 1.0, 3, 3, None),  # close
              (0.15, 1.0, 10**6, 10**6, None))  # lift and hold
CAN_STEP = 0.03  # the largest hand motion the expert asks for in one step, before the arm's lag
ARM_SHARE = 0.38  # the share of a commanded step the arm makes within one control step (measured: 0.0076 / 0.02)


def pick_coke_can_expert(env: GooglePickCokeCanEnv):
    """A waypoint grasp on the true can pose: each step asks for what is left to the phase's goal divided by the
    share of a step the arm makes (so it arrives instead of creeping), and turns the fingers to close across the
    can's long axis (a standing can: any way). Actions are SIMPLER's (base frame; the base faces -x)."""
    can = env.objs[env.can]
    left, right = (env.agent.robot.links_map[f"link_finger_{s}"] for s in ("left", "right"))
    state = {"phase": 0, "k": 0}

    def yaw_error() -> float:
        closing = (left.pose.p[0] - right.pose.p[0]).numpy()
        axis = can.pose.to_transformation_matrix()[0, :3, 1].numpy()  # the can's long axis
        if abs(axis[2]) > 0.7:
            return 0.0
        want = np.arctan2(axis[1], axis[0]) + np.pi / 2
        return float((want - np.arctan2(closing[1], closing[0]) + np.pi / 2) % np.pi - np.pi / 2)

    def goal(phase: int) -> np.ndarray:
        centre = can.pose.p[0].numpy()
        lift = 0.02 if env.orientation == "standing" else 0.0
        return centre + [0.0, 0.0, lift + CAN_PHASES[phase][0]]

    def act(obs, t: int) -> np.ndarray:
        err = goal(state["phase"]) - env.agent.tcp.pose.p[0].numpy()
        _, _, k_min, k_max, tol = CAN_PHASES[state["phase"]]
        near = tol is None or (np.linalg.norm(err) < tol and (state["phase"] or abs(yaw_error()) < 0.1))
        last = state["phase"] == len(CAN_PHASES) - 1
        if not last and (state["k"] >= k_max or (state["k"] >= k_min and near)):
            state["phase"], state["k"] = state["phase"] + 1, 0
            err = goal(state["phase"]) - env.agent.tcp.pose.p[0].numpy()
        state["k"] += 1
        _, grip, *_ = CAN_PHASES[state["phase"]]
        world = np.zeros(3) if grip and state["phase"] == 2 else np.clip(
            np.clip(err, -CAN_STEP, CAN_STEP) / ARM_SHARE, -2 * CAN_STEP, 2 * CAN_STEP)
        yaw = float(np.clip(yaw_error() / ARM_SHARE, -0.3, 0.3)) if state["phase"] == 0 else 0.0
        opening = -1.0 if t == 0 else 0.0  # open once; then only the close phase moves the fingers
        return np.array([-world[0], -world[1], world[2], 0.0, 0.0, yaw, grip or opening], np.float32)

    return act


@register_env("PCDGooglePickCokeCan-v1", max_episode_steps=80)
class GooglePickCokeCanEnv(GoogleSceneEnv):
    """Pick Coke Can (SIMPLER's GraspSingleOpenedCokeCanInScene-v0, visual matching): the empty opened can
    (density 50) on a 5 x 5 grid in one of three orientations; 75 placements (episode id = orientation x 25 +
    grid spot). Success as SIMPLER's (docs/google.md): held and lifted clear of everything else."""

    overlay = "google_coke_can_real_eval_1.png"
    robot_xy, robot_yaw = (0.35, 0.20), 0.0
    can = "opened_coke_can"

    def _load_scene(self, options: dict):
        self._robot_material()
        self._load_table()
        self.objs = {self.can: self._build_model(self.can)}
        self.remove_object_from_greenscreen(self.agent.robot)
        self.remove_object_from_greenscreen(self.objs[self.can])

    def placement(self, episode_id: int) -> tuple[tuple[float, float], np.ndarray, str]:
        orientation = list(CAN_ORIENTATIONS)[(episode_id // len(CAN_GRID)) % len(CAN_ORIENTATIONS)]
        return CAN_GRID[episode_id % len(CAN_GRID)], CAN_ORIENTATIONS[orientation], orientation

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        episode = int(options.get("episode_id", 0))
        xy, quat, self.orientation = self.placement(episode)
        self._drop(self.objs, {self.can: (xy, quat)})
        self._place_robot()
        self.lifted = False
        self.lifts = 0  # steps held and more than 0.02 m up

    def evaluate(self):
        can = self.objs[self.can]
        held = bool(self.agent.is_grasping(can)[0])
        alone = not any(np.linalg.norm(np.sum([pt.impulse for pt in c.points], axis=0)) > 1e-6
                        for c in self._foreign_contacts(can) if c.points)
        rise = float(can.pose.p[0, 2] - self.settled[self.can][0, 2])
        self.lifted = held and (self.lifted or (alone and rise > 0.01))
        significant = self.lifted and rise > 0.02
        self.lifts += int(significant)
        success = self.lifted or self.lifts >= 5
        return dict(success=torch.tensor([success]), is_grasped=torch.tensor([held]),
                    lifted=torch.tensor([self.lifted]), lifts=torch.tensor([self.lifts]))

    def _foreign_contacts(self, actor):
        """The contacts between ``actor`` and anything that is not a link of the robot (by entity name: SAPIEN
        hands out a new Python wrapper for an entity on every access, so identity cannot be compared)."""
        robot = {link._bodies[0].entity.name for link in self.agent.robot.links}
        mine = actor._bodies[0].entity.name
        for contact in self.scene.px.get_contacts():
            names = [b.entity.name for b in contact.bodies]
            if mine in names:
                other = names[1] if names[0] == mine else names[0]
                if other not in robot:
                    yield contact


# SIMPLER's nine robot poses in front of the cabinet, each with its real photo: (overlay, x, y, yaw)
DRAWER_POSES = (("a0", 0.644, -0.179, -0.03), ("a1", 0.765, -0.182, -0.02), ("a2", 0.889, -0.203, -0.06),
                ("b0", 0.652, 0.009, 0.0), ("b1", 0.752, 0.009, 0.0), ("b2", 0.851, 0.035, 0.0),
                ("c0", 0.665, 0.224, 0.0), ("c1", 0.765, 0.222, -0.025), ("c2", 0.865, 0.222, -0.025))
DRAWERS = ("top", "middle", "bottom")
CABINET, CABINET_POSE = "mk_station_recolor.urdf", (-0.295, 0.0, 0.017)


class GoogleDrawerEnv(GoogleSceneEnv):
    """The cabinet scenes (SIMPLER's Open/Close...DrawerCustomInScene-v0, visual matching): no stage (SIMPLER's
    ``dummy_drawer``: a white floor, drawn only), the drawer cabinet fixed at (-0.295, 0, 0.017), its joints free
    (friction 0.05, damping 1), the robot at one of nine poses with that pose's photo, ``simple`` lighting.
    Episode id = pose x 3 + drawer: 27 placements. SIMPLER renders these with ray tracing; this renderer
    rasterises (the departure is not measured)."""

    overlay = "open_drawer_a0.png"
    light = "simple"
    poses, drawers = DRAWER_POSES, DRAWERS
    start_qpos = 0.0

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.stage = "none"  # the drawer scenes have no stage (SIMPLER's dummy_drawer)

    def _load_table(self) -> None:
        builder = self.scene.create_actor_builder()
        builder.add_box_visual(half_size=(10.0, 10.0, 0.017), material=sapien.render.RenderMaterial(
            base_color=[1.0, 1.0, 1.0, 1.0]))
        builder.initial_pose = sapien.Pose()
        builder.build_static(name="arena")

    def _load_scene(self, options: dict):
        self._load_table()
        loader = self.scene.create_urdf_loader()
        loader.fix_root_link = True
        builder = loader.parse(str(asset_root() / DATA / "custom" / CABINET))["articulation_builders"][0]
        builder.initial_pose = sapien.Pose(p=CABINET_POSE)
        self.cabinet = builder.build(name="cabinet")
        for joint in self.cabinet.active_joints:
            joint.set_friction(0.05)
            joint.set_drive_properties(stiffness=0.0, damping=1.0)
        self.remove_object_from_greenscreen(self.agent.robot)
        self.remove_object_from_greenscreen(self.cabinet)
        size = (640, 512)
        self.photos = {name: common.to_tensor(cv2.resize(cv2.cvtColor(cv2.imread(
            str(asset_root() / DATA / "real_inpainting" / f"open_drawer_{name}.png")), cv2.COLOR_BGR2RGB), size),
            device=self.device) for name, *_ in self.poses}

    def placement(self, episode_id: int) -> tuple[tuple, str]:
        pose = self.poses[(episode_id // len(self.drawers)) % len(self.poses)]
        return pose, self.drawers[episode_id % len(self.drawers)]

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        (name, x, y, yaw), self.drawer = self.placement(int(options.get("episode_id", 0)))
        self.robot_xy, self.robot_yaw = (x, y), yaw
        self._rgb_overlay_images["overhead_camera"] = self.photos[name]
        names = [j.name for j in self.cabinet.active_joints]
        self.joint = names.index(f"{self.drawer}_drawer_joint")
        qpos = torch.zeros(1, len(names))
        qpos[0, self.joint] = self.start_qpos
        self.cabinet.set_qpos(qpos)
        self.cabinet.set_qvel(torch.zeros(1, len(names)))
        self._place_robot()

    def drawer_qpos(self) -> float:
        return float(self.cabinet.get_qpos()[0, self.joint])


@register_env("PCDGoogleOpenDrawer-v1", max_episode_steps=113)
class GoogleOpenDrawerEnv(GoogleDrawerEnv):
    """Open Drawer: success when the drawer's joint is at least 0.15 (SIMPLER's rule)."""

    def evaluate(self):
        q = self.drawer_qpos()
        return dict(success=torch.tensor([q >= 0.15]), drawer_qpos=torch.tensor([q]))


@register_env("PCDGoogleCloseDrawer-v1", max_episode_steps=113)
class GoogleCloseDrawerEnv(GoogleDrawerEnv):
    """Close Drawer: the drawer starts open at 0.2; success when its joint is at most 0.05 (SIMPLER's rule)."""

    start_qpos = 0.2

    def evaluate(self):
        q = self.drawer_qpos()
        return dict(success=torch.tensor([q <= 0.05]), drawer_qpos=torch.tensor([q]))


APPLE_GRID = [(x, y) for x in np.linspace(-0.08, -0.02, 3) for y in np.linspace(-0.02, 0.08, 3)]


@register_env("PCDGoogleAppleDrawer-v1", max_episode_steps=200)
class GoogleAppleDrawerEnv(GoogleDrawerEnv):
    """Apple Drawer (SIMPLER's PlaceIntoClosedTopDrawerCustomInScene-v0, visual matching): the closed top drawer,
    the robot at pose a0, b0 or c0, ``baked_apple_v2`` dropped onto the cabinet at one of 3 x 3 spots: 27
    placements (episode id = pose x 9 + spot). Success as SIMPLER's: the drawer open (joint > 0.05) and the apple
    touching the drawer's third collision shape on at least 3 steps of the episode."""

    poses = tuple(p for p in DRAWER_POSES if p[0] in ("a0", "b0", "c0"))
    drawers = ("top",)
    model_json = "info_pick_custom_baked_tex_v1.json"
    apple = "baked_apple_v2"

    def _load_scene(self, options: dict):
        super()._load_scene(options)
        self.objs = {self.apple: self._build_model(self.apple)}
        self.remove_object_from_greenscreen(self.objs[self.apple])
        self.bottom = self.cabinet.links_map["top_drawer"]._bodies[0].collision_shapes[2]

    def placement(self, episode_id: int) -> tuple[tuple, str, tuple[float, float]]:
        pose = self.poses[(episode_id // len(APPLE_GRID)) % len(self.poses)]
        return pose, "top", APPLE_GRID[episode_id % len(APPLE_GRID)]

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        (name, x, y, yaw), self.drawer, spot = self.placement(int(options.get("episode_id", 0)))
        self.robot_xy, self.robot_yaw = (x, y), yaw
        self._rgb_overlay_images["overhead_camera"] = self.photos[name]
        names = [j.name for j in self.cabinet.active_joints]
        self.joint = names.index("top_drawer_joint")
        self.cabinet.set_qpos(torch.zeros(1, len(names)))
        self.cabinet.set_qvel(torch.zeros(1, len(names)))
        self._drop(self.objs, {self.apple: (spot, [1.0, 0.0, 0.0, 0.0])})
        self._place_robot()
        self.touches = 0  # steps on which the apple touched the drawer's bottom

    def evaluate(self):
        q = self.drawer_qpos()
        apple = self.objs[self.apple]._bodies[0]
        impulse = np.zeros(3)
        for contact in self.scene.px.get_contacts():
            if apple in contact.bodies and self.bottom in contact.shapes:
                impulse += np.sum([pt.impulse for pt in contact.points], axis=0) if contact.points else 0.0
        self.touches += int(np.linalg.norm(impulse) > 1e-3)
        opened = q > 0.05
        return dict(success=torch.tensor([opened and self.touches >= 3]), drawer_qpos=torch.tensor([q]),
                    drawer_open=torch.tensor([opened]), touches=torch.tensor([self.touches]))


# SIMPLER's Move Near objects (MoveNearGoogleBakedTexInScene-v0): five triplets, two layouts of their centres, each
# ordered (source, target) pair of a triplet
NEAR_TRIPLETS = (("blue_plastic_bottle", "baked_opened_pepsi_can", "orange"),
                 ("baked_opened_7up_can", "baked_apple", "baked_sponge"),
                 ("baked_opened_coke_can", "baked_opened_redbull_can", "baked_apple"),
                 ("baked_sponge", "blue_plastic_bottle", "baked_opened_7up_can"),
                 ("orange", "baked_opened_pepsi_can", "baked_opened_redbull_can"))
NEAR_LAYOUTS = (((-0.33, 0.04), (-0.33, 0.34), (-0.13, 0.19)), ((-0.13, 0.04), (-0.33, 0.19), (-0.13, 0.34)))
NEAR_PAIRS = tuple((i, j) for i in range(3) for j in range(3) if i != j)
NEAR_QUATS = {"blue_plastic_bottle": euler2quat(np.pi / 2, 0, np.pi / 2),
              "baked_opened_pepsi_can": euler2quat(np.pi / 2, 0, 0),
              "orange": euler2quat(0, 0, np.pi / 2), "baked_opened_7up_can": euler2quat(np.pi / 2, 0, 0),
              "baked_apple": np.array([1.0, 0, 0, 0]), "baked_sponge": euler2quat(0, 0, np.pi / 2),
              "baked_opened_coke_can": euler2quat(np.pi / 2, 0, 0),
              "baked_opened_redbull_can": euler2quat(np.pi / 2, 0, 0)}
NEAR_DENSITY = {"baked_apple": 200, "orange": 200}  # SIMPLER's toy fruit
# Stand-ins for models whose visual mesh the lab's copy lacks (docs/google.md): the same bottle with its baked
# texture, and for the Red Bull can (no visual of any of its versions) the first other can not in the triplet
BOTTLE_STAND_IN = {"blue_plastic_bottle": "baked_blue_plastic_bottle"}
CAN_STAND_INS = ("baked_opened_7up_can", "baked_opened_pepsi_can", "baked_opened_coke_can")
PARKING = (20.0, 0.0)  # where the models an episode does not use wait, on a shelf out of every view


def near_models(triplet: tuple[str, ...], has_visual) -> tuple[tuple[str, ...], dict[str, str]]:
    """The models a triplet is drawn with, and which stood in for which (``has_visual(model)``: its mesh exists)."""
    used, swaps = [], {}
    for model in triplet:
        drawn = model
        if not has_visual(model):
            drawn = BOTTLE_STAND_IN.get(model) or next(c for c in CAN_STAND_INS if c not in triplet and c not in used)
            swaps[model] = drawn
        used.append(drawn)
    return tuple(used), swaps


@register_env("PCDGoogleMoveNear-v1", max_episode_steps=80)
class GoogleMoveNearEnv(GoogleSceneEnv):
    """Move Near (SIMPLER's MoveNearGoogleBakedTexInScene-v0, visual matching): 5 triplets x 2 layouts x 6
    (source, target) pairs = 60 placements (episode id = triplet x 12 + layout x 6 + pair), SIMPLER's
    orientations and densities, contact offset 0.005. A model the asset copy draws no visual for is replaced by
    ``near_models``'s stand-in, in ``swaps``. Success as SIMPLER's (docs/google.md)."""

    overlay = "google_move_near_real_eval_1.png"
    model_json = "info_pick_custom_baked_tex_v0.json"
    robot_xy, robot_yaw = (0.35, 0.21), -0.09

    @property
    def _default_sim_config(self):
        return SimConfig(sim_freq=513, control_freq=3, scene_config=SceneConfig(contact_offset=0.005))

    def _load_scene(self, options: dict):
        self._robot_material()
        self._load_table()
        builder = self.scene.create_actor_builder()  # the parking shelf
        builder.add_box_collision(half_size=(1.0, 2.0, 0.02))
        builder.initial_pose = sapien.Pose(p=[*PARKING, TABLE_HEIGHT - 0.02])
        builder.build_static(name="parking")
        self.triplets = [near_models(t, lambda m: model_files(m)[1] is not None) for t in NEAR_TRIPLETS]
        names = sorted({m for drawn, _ in self.triplets for m in drawn})
        self.objs = {m: self._build_model(m, density=NEAR_DENSITY.get(m)) for m in names}
        self.remove_object_from_greenscreen(self.agent.robot)
        for actor in self.objs.values():
            self.remove_object_from_greenscreen(actor)

    def placement(self, episode_id: int) -> dict:
        e = episode_id % (len(NEAR_TRIPLETS) * len(NEAR_LAYOUTS) * len(NEAR_PAIRS))
        triplet = e // (len(NEAR_LAYOUTS) * len(NEAR_PAIRS))
        layout = NEAR_LAYOUTS[(e % (len(NEAR_LAYOUTS) * len(NEAR_PAIRS))) // len(NEAR_PAIRS)]
        source, target = NEAR_PAIRS[e % len(NEAR_PAIRS)]
        drawn, swaps = self.triplets[triplet]
        return dict(models=drawn, swaps=swaps, source=drawn[source], target=drawn[target], layout=layout,
                    asked=NEAR_TRIPLETS[triplet])

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        self.episode = self.placement(int(options.get("episode_id", 0)))
        models, self.swaps = self.episode["models"], self.episode["swaps"]
        for k, (name, actor) in enumerate(self.objs.items()):  # the rest wait on the shelf
            if name not in models:
                actor.set_pose(sapien.Pose(p=[PARKING[0], PARKING[1] - 1.5 + 0.3 * k, TABLE_HEIGHT + 0.1]))
        asked = dict(zip(models, self.episode["asked"], strict=True))
        self._drop({m: self.objs[m] for m in models},
                   {m: (xy, NEAR_QUATS[asked[m]]) for m, xy in zip(models, self.episode["layout"], strict=True)})
        self.source, self.target = self.episode["source"], self.episode["target"]
        self.bbox = {}
        for m in (self.source, self.target):  # SIMPLER's bbox extents in the world frame after settling
            info = self.models[m]["bbox"]
            size = np.array(info["max"]) - np.array(info["min"])
            self.bbox[m] = quat2mat(self.objs[m].pose.q[0].numpy()) @ size
        self._place_robot()

    def evaluate(self):
        models = self.episode["models"]
        pos = {m: self.objs[m].pose.p[0].numpy() for m in models}
        settled = {m: self.settled[m][0].numpy() for m in models}
        others = [m for m in models if m not in (self.source, self.target)]
        fell = {m: pos[m][2] - settled[m][2] for m in models}
        kept = all(fell[m] > -0.02 for m in others) and fell[self.source] > -0.15 and fell[self.target] > -0.15
        moved = {m: float(np.linalg.norm(pos[m][:2] - settled[m][:2])) for m in models}
        source_moved = moved[self.source]
        correct = source_moved > 0.03 and all(moved[m] < source_moved for m in models if m != self.source)
        gap = float(np.linalg.norm(pos[self.source][:2] - pos[self.target][:2]))
        reach = (np.linalg.norm(self.bbox[self.target][:2]) + np.linalg.norm(self.bbox[self.source][:2])) / 2
        near = gap < reach + 0.10
        closest = all(gap < float(np.linalg.norm(pos[self.source][:2] - pos[m][:2])) + 0.01
                      for m in models if m != self.source)
        success = kept and correct and near and closest
        return dict(success=torch.tensor([success]), moved_correct_obj=torch.tensor([correct]),
                    near_tgt_obj=torch.tensor([bool(near)]), all_obj_keep_height=torch.tensor([kept]))
