"""SIMPLER's static Google robot (``google_robot_static``) as a ManiSkill3 agent, with SIMPLER's controllers.

ManiSkill3 3.0.1 ships a ``googlerobot`` agent that loads the mobile description (wheels: 15 joints) and defines
no controller of its own. SIMPLER's evaluations use the wheel-fixed description (11 joints), the recoloured
visual-matching variants of it, an end-effector delta-pose arm controller and a mimic gripper (docs/google.md
has the numbers and where they were read). This module registers one agent per description:
``googlerobot_static`` and ``googlerobot_static_<urdf version>``.

What differs from SIMPLER (docs/google.md, "What ManiSkill3 offers the port"):
- the arm's plan (``PlannedEEPoseController``) is SIMPLER's kind, simplified: it starts where the previous plan
  stood at the end of the last control step and is velocity and acceleration limited, but starts at rest and
  has no jerk limit;
- ManiSkill3's controller reads the rotation delta as XYZ Euler angles, ManiSkill2's as a rotation vector:
  the scenes take SIMPLER's rotation vector and convert it (``google_scenes.rotvec_action``);
- the gripper clips its accumulated target as SIMPLER's does (``ClippedMimicController``), but neither repeats
  the last target for small actions nor plans its motion;
- the head is held by its own drives (SIMPLER's arm controller carries it; ManiSkill3's IK takes only the
  joints on the chain to the hand);
- measured by hand (8 steps of 0.02 m along the base's x, SIMPLER's gains, 3 Hz): the hand moved 0.0076 m a
  step with this plan, 0.0045 m with ManiSkill3's linear interpolation (the joints' damping over stiffness is
  ~0.6 s against a 0.33 s control step). SIMPLER's own figure is not measured here (no SIMPLER install); to be
  settled before any policy runs on these scenes.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sapien
import torch
from mani_skill import ASSET_DIR
from mani_skill.agents.base_agent import BaseAgent
from mani_skill.agents.controllers import PDEEPoseControllerConfig, PDJointPosMimicControllerConfig, deepcopy_dict
from mani_skill.agents.controllers.pd_ee_pose import PDEEPoseController
from mani_skill.agents.controllers.pd_joint_pos import PDJointPosMimicController
from mani_skill.agents.registration import register_agent
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import common

from workers.runtime import cache_dir

DESCRIPTION = "robots/googlerobot/google_robot_meta_sim_fix_wheel_fix_fingertip{}.urdf"
URDF_VERSIONS = ("", "recolor_tabletop_visual_matching_1", "recolor_tabletop_visual_matching_2",
                 "recolor_cabinet_visual_matching_1")
ARM_JOINTS = ("joint_torso", "joint_shoulder", "joint_bicep", "joint_elbow", "joint_forearm", "joint_wrist",
              "joint_gripper")
# SIMPLER's arm controller also drives the head (its IK leaves the head where it is); ManiSkill3's IK takes only
# joints on the chain to the end effector, so here the head is held at its rest pose by its own drives, with
# SIMPLER's gains for those two joints (stiffness 2000, damping 900, force 100)
HEAD_JOINTS, HEAD_GAINS = ("joint_head_pan", "joint_head_tilt"), (2000.0, 900.0, 100.0)
GRIPPER_JOINTS = ("joint_finger_right", "joint_finger_left")
# SIMPLER's rest pose, by joint (its active-joint order: the arm, the fingers, the head)
REST = {"joint_torso": -0.2639457174606611, "joint_shoulder": 0.0831913360274175, "joint_bicep": 0.5017611504652179,
        "joint_elbow": 1.156859026208673, "joint_forearm": 0.028583671314766423, "joint_wrist": 1.592598203487462,
        "joint_gripper": -1.080652960128774, "joint_finger_right": 0.0, "joint_finger_left": 0.0,
        "joint_head_pan": -0.00285961, "joint_head_tilt": 0.7851361}
BASE_HEIGHT = 0.06205 + 0.017  # the base's height plus the ground offset of SIMPLER's default scene
# SIMPLER's google_robot_static camera; ManiSkill3's googlerobot agent carries the "manual tuned" variant
INTRINSIC = np.array([[425.0, 0, 320.0], [0, 425.0, 256.0], [0, 0, 1]])
ARM_STIFFNESS = (1700.0, 1737.0471680861954, 979.975871856535, 930.0, 1212.154500274304, 432.96500923932535,
                 468.0013365498738)
ARM_DAMPING = (1059.9791902443303, 1010.4720585373592, 767.2803161582076, 680.0, 674.9946964336588,
               274.613381336198, 340.532560578637)
ARM_FORCE = (300, 300, 100, 100, 100, 100, 100)
CONTROL_MODE = "arm_pd_ee_delta_pose_align_gripper_pd_joint_target_delta_pos"


def _materials() -> dict:
    """The finger, fingertip, nail and base frictions SIMPLER sets (a URDF has no contact tags)."""
    finger, nail = 0.1, 0.01  # patch radii: torsional friction
    mats = dict(finger_mat=dict(static_friction=2.0, dynamic_friction=2.0, restitution=0.0),
                finger_tip_mat=dict(static_friction=2.0, dynamic_friction=2.0, restitution=0.0),
                finger_nail_mat=dict(static_friction=0.1, dynamic_friction=0.1, restitution=0.0),
                base_mat=dict(static_friction=0.1, dynamic_friction=0.0, restitution=0.0))
    links = {"link_base": dict(material="base_mat", patch_radius=0.1, min_patch_radius=0.1)}
    for side in ("left", "right"):
        links[f"link_finger_{side}"] = dict(material="finger_mat", patch_radius=finger, min_patch_radius=finger)
        links[f"link_finger_tip_{side}"] = dict(material="finger_tip_mat", patch_radius=finger,
                                                min_patch_radius=finger)
        links[f"link_finger_nail_{side}"] = dict(material="finger_nail_mat", patch_radius=nail,
                                                 min_patch_radius=nail)
    return dict(_materials=mats, link=links)


class PlannedEEPoseController(PDEEPoseController):
    """ManiSkill3's end-effector delta-pose controller, its per-control-step interpolation replaced by SIMPLER's
    kind of plan (docs/google.md, "What ManiSkill3 offers the port"): each plan starts where the previous plan
    stood at the end of the last control step (ahead of the lagging joints), not at the sensed joints, and runs a
    straight joint-space line under a velocity and acceleration limited (trapezoidal) time law, so a short move
    ends within the control step. Departures from SIMPLER, unmeasured: every plan starts at rest (SIMPLER carries
    the previous plan's velocity), and there is no jerk limit."""

    config: PlannedEEPoseControllerConfig

    def reset(self):
        super().reset()
        self._path = None

    def set_action(self, action):
        super().set_action(action)  # the IK target (config.interpolate is off: it also sets it as drive target)
        start = self.qpos if self._path is None else self._path[min(self._sim_steps, len(self._path) - 1)]
        self._path = straight_line_plan(start, self._target_qpos, self.config.vlim, self.config.alim,
                                        1.0 / (self._control_freq * self._sim_steps))
        self._step = 0

    def before_simulation_step(self):
        self._step += 1
        self.set_drive_targets(self._path[min(self._step, len(self._path) - 1)])


@dataclass
class PlannedEEPoseControllerConfig(PDEEPoseControllerConfig):
    vlim: float = 1.5  # SIMPLER's arm limits: rad/s, rad/s^2
    alim: float = 2.0
    controller_cls = PlannedEEPoseController


def straight_line_plan(start: torch.Tensor, goal: torch.Tensor, vlim: float, alim: float, dt: float) -> torch.Tensor:
    """Waypoints [T + 1, *start.shape] every ``dt`` from ``start`` to ``goal`` along the straight joint-space line,
    timed by the slowest joint's trapezoidal profile (from rest to rest, |velocity| <= vlim, |acceleration| <=
    alim); the last waypoint is ``goal``."""
    span = float((goal - start).abs().max())
    if span == 0.0:
        return torch.stack([start, goal])
    ramp = vlim * vlim / alim  # the distance of a full acceleration to vlim and back down
    t_acc = min(vlim / alim, (span / alim) ** 0.5)
    v_top = alim * t_acc
    total = 2 * t_acc + max(0.0, span - ramp) / vlim
    t = torch.arange(1, int(np.ceil(total / dt)) + 1, dtype=torch.float64) * dt
    t = t.clamp(max=total)
    rising, falling = t.clamp(max=t_acc), (t - (total - t_acc)).clamp(min=0.0)
    travelled = 0.5 * alim * rising**2 + v_top * (t - rising).clamp(min=0.0) - 0.5 * alim * falling**2
    share = (travelled / span).clamp(0.0, 1.0).to(start.dtype)
    share[-1] = 1.0
    shape = (-1,) + (1,) * start.dim()
    return torch.cat([start[None], start[None] + share.view(shape) * (goal - start)[None]])


class ClippedMimicController(PDJointPosMimicController):
    """ManiSkill3's mimic gripper with SIMPLER's ``clip_target``: the accumulated delta target is kept within the
    joints' limits widened by ``clip_thres`` (without it, four "close" actions leave a target four closings deep
    and the next "open" does not open: measured by hand, the fingers stayed shut for three "open" steps)."""

    config: ClippedMimicControllerConfig

    def set_action(self, action):
        super().set_action(action)
        limits = self.articulation.get_qlimits()[:, self.active_joint_indices]
        thres = self.config.clip_thres
        self._target_qpos = torch.clamp(self._target_qpos, limits[..., 0] - thres, limits[..., 1] + thres)
        self.set_drive_targets(self._target_qpos)


@dataclass
class ClippedMimicControllerConfig(PDJointPosMimicControllerConfig):
    clip_thres: float = 0.01  # SIMPLER's clip_target_thres
    controller_cls = ClippedMimicController


class GoogleRobotStatic(BaseAgent):
    uid = "googlerobot_static"
    urdf_path = f"{ASSET_DIR}/{DESCRIPTION.format('')}"
    urdf_config = _materials()
    ee_link_name = "link_gripper_tcp"

    @property
    def _controller_configs(self):
        arm = PlannedEEPoseControllerConfig(
            joint_names=list(ARM_JOINTS), pos_lower=-1.0, pos_upper=1.0, rot_lower=-np.pi / 2, rot_upper=np.pi / 2,
            stiffness=list(ARM_STIFFNESS), damping=list(ARM_DAMPING), force_limit=list(ARM_FORCE), friction=0.0,
            ee_link=self.ee_link_name, urdf_path=kinematics_urdf(self.urdf_path), use_delta=True,
            frame="root_translation:root_aligned_body_rotation", normalize_action=False, drive_mode="force")
        # the two fingers as one (mimic); -1.31..1.31 as SIMPLER ("a trick to have force when grasping")
        gripper = ClippedMimicControllerConfig(
            joint_names=list(GRIPPER_JOINTS), lower=-1.3 - 0.01, upper=1.3 + 0.01, stiffness=200, damping=8,
            force_limit=60, use_delta=True, use_target=True, normalize_action=True, drive_mode="force",
            mimic={"joint_finger_left": {"joint": "joint_finger_right"}})
        return deepcopy_dict({CONTROL_MODE: dict(arm=arm, gripper=gripper)})

    @property
    def _sensor_configs(self):
        return [CameraConfig(uid="overhead_camera", pose=sapien.Pose([0, 0, 0], [0.5, 0.5, -0.5, 0.5]), width=640,
                             height=512, entity_uid="link_camera", intrinsic=INTRINSIC)]

    def _after_loading_articulation(self):
        names = [j.name for j in self.robot.active_joints]
        if sorted(names) != sorted(REST):
            raise ValueError(f"{self.urdf_path}: active joints {names}, expected SIMPLER's static robot's "
                             f"{sorted(REST)}")
        self.rest_qpos = np.array([REST[n] for n in names], dtype=np.float32)
        self.fingers = {side: (self.robot.links_map[f"link_finger_{side}"],
                               self.robot.links_map[f"link_finger_tip_{side}"]) for side in ("left", "right")}

    def _after_init(self):
        self.tcp = self.robot.links_map[self.ee_link_name]
        stiffness, damping, force = HEAD_GAINS
        for name in HEAD_JOINTS:
            joint = self.robot.active_joints_map[name]
            joint.set_drive_properties(stiffness, damping, force_limit=force, mode="force")
            joint.set_drive_target(REST[name])

    def is_grasping(self, object, min_force: float = 1e-6, max_angle: float = 80):
        """SIMPLER's grasp check: on each side, the finger or its tip pushes on ``object`` (any force) within
        ``max_angle`` degrees of the direction that opens the gripper (the link's y axis)."""
        sides = []
        for links in self.fingers.values():
            side = None
            for link in links:
                force = self.scene.get_pairwise_contact_forces(link, object)
                opening = link.pose.to_transformation_matrix()[..., :3, 1]
                ok = torch.logical_and(torch.linalg.norm(force, axis=1) >= min_force,
                                       torch.rad2deg(common.compute_angle_between(opening, force)) <= max_angle)
                side = ok if side is None else torch.logical_or(side, ok)
            sides.append(side)
        return torch.logical_and(*sides)


def _variant(version: str) -> type[GoogleRobotStatic]:
    path = f"{ASSET_DIR}/{DESCRIPTION.format('_' + version)}"
    return type(f"GoogleRobotStatic_{version}", (GoogleRobotStatic,), {"uid": f"googlerobot_static_{version}",
                                                                       "urdf_path": path})


AGENTS = {"": register_agent()(GoogleRobotStatic),
          **{v: register_agent()(_variant(v)) for v in URDF_VERSIONS[1:]}}


def agent_uid(urdf_version: str | None) -> str:
    """The agent for one of SIMPLER's URDF versions (None or "" for the plain description)."""
    version = urdf_version or ""
    if version not in AGENTS:
        raise ValueError(f"urdf_version '{version}' is not one of SIMPLER's {list(URDF_VERSIONS)}")
    return AGENTS[version].uid


def kinematics_urdf(urdf_path: str) -> str:
    """The description for the end-effector controller's IK (Pinocchio, through urdfdom): a copy without the
    ``-inf``/``inf`` limits the fixed wheel joints carry, which urdfdom cannot parse (SAPIEN's loader, which
    builds the articulation from the original, can). Written once into the project's cache."""
    source = Path(urdf_path)
    target = cache_dir() / "google_robot" / source.name
    if not target.exists() or target.stat().st_mtime < source.stat().st_mtime:
        text = re.sub(r'\s(lower|upper)="-?inf"', "", source.read_text())
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text)
    return str(target)
