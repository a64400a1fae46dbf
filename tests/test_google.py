"""SIMPLER's Google-robot scenes on ManiSkill3 (workers/simulators/google_robot.py, google_scenes.py): work in
progress, not yet a project task. They need SIMPLER's Google-robot assets, which the lab keeps beside the
checkout (never copied into it): the scene test points MS_ASSET_DIR at that folder in a child process
(ManiSkill fixes its asset folder when first imported) and skips where it is absent."""

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT

SHARED = ROOT.parent / "shared" / "simpler_google"
needs_assets = pytest.mark.skipif(not (SHARED / "data").is_dir(),
                                  reason=f"no SIMPLER Google-robot assets at {SHARED}")

SCENE_CHECK = """
import json
import numpy as np
import gymnasium as gym
import mani_skill.envs  # noqa: F401
from workers.simulators import brdf_lut, google_robot, google_scenes  # noqa: F401  (registers the scene)
from workers.simulators.google_robot import kinematics_urdf

brdf_lut.install()
env = gym.make("PCDGooglePickCokeCan-v1", obs_mode="rgb+segmentation", render_mode="rgb_array", sim_backend="cpu",
               render_backend="cpu", control_mode=google_robot.CONTROL_MODE, num_envs=1)
u = env.unwrapped
out = {"stage": u.stage, "agent": u.agent.uid, "action": list(env.action_space.shape),
       "joints": {j.name: float(q) for j, q in zip(u.agent.robot.active_joints, [0] * 11)}}
obs, _ = env.reset(seed=0, options={"episode_id": 0})
cam = obs["sensor_data"]["overhead_camera"]
rgb, seg = cam["rgb"][0].numpy(), cam["segmentation"][0, ..., 0].numpy()
can = u.objs[u.can]
keep = np.isin(seg, u._segmentation_ids_to_keep.numpy())
photo = u._rgb_overlay_images["overhead_camera"].numpy()
out.update(shape=list(rgb.shape), can_pixels=int(np.isin(seg, can.per_scene_id.numpy()).sum()),
           robot_pixels=int(keep.sum()), background_is_photo=bool((rgb[~keep] == photo[~keep]).all()),
           can_z=float(u.settled[u.can][0, 2]), can_xy=[float(v) for v in can.pose.p[0, :2]],
           qpos={j.name: float(q) for j, q in zip(u.agent.robot.active_joints, u.agent.robot.get_qpos()[0])},
           kinematics_has_inf="inf" in open(kinematics_urdf(u.agent.urdf_path)).read())
tcp = u.agent.tcp.pose.p[0].numpy().copy()
for _ in range(3):
    obs, _, _, _, info = env.step(np.array([-0.02, 0, 0, 0, 0, 0, 0], np.float32))  # base frame -x
out["tcp_moved"] = (u.agent.tcp.pose.p[0].numpy() - tcp).tolist()
out["success"] = bool(info["success"][0])
from scipy.spatial.transform import Rotation
arm = u.agent.controller.controllers["arm"]
before = Rotation.from_quat(arm.ee_pose_at_base.q[0].numpy()[[1, 2, 3, 0]])
rotvec = np.array([0.2, -0.15, 0.1])
env.step(np.array([0, 0, 0, *rotvec, 0], np.float32))
target = Rotation.from_quat(arm._target_pose.q[0].numpy()[[1, 2, 3, 0]])
out["rotation_error_deg"] = float(np.degrees(((Rotation.from_rotvec(rotvec) * before).inv() * target).magnitude()))
fingers = [u.agent.robot.active_joints_map[n].active_index[0] for n in google_robot.GRIPPER_JOINTS]
for _ in range(3):
    env.step(np.array([0, 0, 0, 0, 0, 0, 1.0], np.float32))  # close, and close again
out["closed"] = [float(v) for v in u.agent.robot.get_qpos()[0, fingers]]
env.step(np.array([0, 0, 0, 0, 0, 0, -1.0], np.float32))  # one open
out["opened"] = [float(v) for v in u.agent.robot.get_qpos()[0, fingers]]
out["euler_reading_deg"] = float(np.degrees(((Rotation.from_rotvec(rotvec) * before).inv()
                                             * Rotation.from_euler("XYZ", rotvec) * before).magnitude()))
# the scene's scripted expert on episode 62: the can laid along x, so the fingers must turn a quarter first
env.reset(seed=62, options={"episode_id": 62})
act, lifted_at = google_scenes.pick_coke_can_expert(u), None
for t in range(80):
    _, _, _, _, info = env.step(act(None, t))
    if bool(info["success"][0]):
        lifted_at = t
        break
out["scripted_grasp_success_step"] = lifted_at
out["scripted_grasp_held"] = bool(info["is_grasped"][0])
import torch
from workers.simulators.google_robot import straight_line_plan
plan = straight_line_plan(torch.zeros(1, 7), torch.full((1, 7), 0.05), 1.5, 2.0, 1 / 513)
vel = plan.diff(dim=0) * 513
out["plan"] = dict(steps=len(plan), start=float(plan[0].abs().max()), end=float(plan[-1].min()),
                   vmax=float(vel.abs().max()), amax=float((vel.diff(dim=0) * 513).abs().max()),
                   monotone=bool((plan.diff(dim=0) >= 0).all()))
print(json.dumps(out))
"""


@needs_assets
@pytest.mark.sim
def test_the_pick_coke_can_scene_builds_the_static_robot_renders_the_photo_and_settles_the_can():
    """The wheel-fixed robot at SIMPLER's rest pose, the 640x512 overhead camera with the real photo behind the
    robot and can, the empty can dropped onto the stand-in table at its first grid spot, and the end-effector
    controller moving the hand along the base's -x (world +x: the base is turned by pi); the arm's plan keeps to
    its velocity and acceleration limits."""
    env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
    run = subprocess.run([sys.executable, "-c", SCENE_CHECK], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    got = json.loads(run.stdout.strip().splitlines()[-1])
    assert got["stage"] == "substitute" and got["agent"] == "googlerobot_static" and got["action"] == [7]
    assert len(got["joints"]) == 11 and "joint_wheel_left" not in got["joints"]
    assert got["qpos"]["joint_head_tilt"] == pytest.approx(0.7851361, abs=1e-3)
    assert got["qpos"]["joint_elbow"] == pytest.approx(1.156859026208673, abs=1e-3)
    assert got["shape"] == [512, 640, 3] and got["can_pixels"] > 500 and got["robot_pixels"] > 10_000
    assert got["background_is_photo"]
    assert got["can_z"] == pytest.approx(0.87 + 0.033, abs=0.005)  # lying: its radius above the table top
    assert got["can_xy"] == pytest.approx([-0.35, -0.02], abs=0.01)
    assert not got["kinematics_has_inf"]
    moved = got["tcp_moved"]
    assert moved[0] > 0.015 and abs(moved[1]) < 0.003 and not got["success"]  # 3 x 0.0076 m measured (not 0.06)
    # the rotation is SIMPLER's rotation vector, applied in the base's axes (read as Euler angles it would be off)
    assert got["rotation_error_deg"] < 1e-3 and got["euler_reading_deg"] > 0.5
    # the gripper's target stays within its limits (SIMPLER's clip), so one "open" opens after any closings
    assert min(got["closed"]) > 0.8 and max(got["opened"]) < 0.05
    # the expert turns the fingers across the can and lifts it: SIMPLER's rule fires (held, up more than 0.01 m
    # with only the robot touching)
    assert got["scripted_grasp_success_step"] is not None and got["scripted_grasp_held"], got
    plan = got["plan"]  # 0.05 rad from rest to rest at 2 rad/s^2: 2 x sqrt(0.05 / 2) = 0.316 s, peak 0.316 rad/s
    assert plan["start"] == 0 and plan["end"] == pytest.approx(0.05) and plan["monotone"]
    assert plan["steps"] == 1 + 163 and plan["vmax"] == pytest.approx(0.316, abs=0.01) and plan["amax"] < 2.1


DRAWER_CHECK = """
import json
import numpy as np
import gymnasium as gym
import mani_skill.envs  # noqa: F401
from workers.simulators import brdf_lut, google_robot, google_scenes  # noqa: F401  (registers the scenes)

brdf_lut.install()
out = {}
for env_id in ("PCDGoogleOpenDrawer-v1", "PCDGoogleCloseDrawer-v1"):
    env = gym.make(env_id, obs_mode="rgb+segmentation", render_mode="rgb_array", sim_backend="cpu",
                   render_backend="cpu", control_mode=google_robot.CONTROL_MODE, num_envs=1)
    u = env.unwrapped
    obs, _ = env.reset(seed=0, options={"episode_id": 22})  # pose 7 (c1), the middle drawer
    cam = obs["sensor_data"]["overhead_camera"]
    rgb, seg = cam["rgb"][0].numpy(), cam["segmentation"][0, ..., 0].numpy()
    keep = np.isin(seg, u._segmentation_ids_to_keep.numpy())
    cabinet = np.isin(seg, np.concatenate([link.per_scene_id.numpy() for link in u.cabinet.links]))
    photo = u._rgb_overlay_images["overhead_camera"].numpy()
    for _ in range(2):
        obs, _, _, _, info = env.step(np.zeros(7, np.float32))
    out[env_id] = dict(drawer=u.drawer, robot=[float(v) for v in u.agent.robot.pose.p[0, :2]], stage=u.stage,
                       qpos=u.drawer_qpos(), cabinet_pixels=int(cabinet.sum()),
                       photo_c1=bool((photo == u.photos["c1"].numpy()).all()),
                       background_is_photo=bool((rgb[~keep] == photo[~keep]).all()), success=bool(info["success"][0]))
    env.close()
env = gym.make("PCDGoogleAppleDrawer-v1", obs_mode="rgb+segmentation", render_mode="rgb_array", sim_backend="cpu",
               render_backend="cpu", control_mode=google_robot.CONTROL_MODE, num_envs=1)
u = env.unwrapped
obs, _ = env.reset(seed=0, options={"episode_id": 13})  # pose b0, the grid's centre spot
seg = obs["sensor_data"]["overhead_camera"]["segmentation"][0, ..., 0].numpy()
apple = u.objs[u.apple]
obs, _, _, _, info = env.step(np.zeros(7, np.float32))
out["apple"] = dict(robot=[float(v) for v in u.agent.robot.pose.p[0, :2]], drawer=u.drawer,
                    apple=[float(v) for v in apple.pose.p[0]],
                    pixels=int(np.isin(seg, apple.per_scene_id.numpy()).sum()),
                    photo_b0=bool((u._rgb_overlay_images["overhead_camera"].numpy() == u.photos["b0"].numpy()).all()),
                    success=bool(info["success"][0]), touches=int(info["touches"][0]))
import sapien
import torch
qpos = torch.zeros(1, len(u.cabinet.active_joints))
qpos[0, u.joint] = 0.25  # the top drawer pulled open, the apple put on its bottom: the rule must fire
u.cabinet.set_qpos(qpos)
bottom = u.cabinet.links_map["top_drawer"].pose.sp * u.bottom.local_pose
apple.set_pose(sapien.Pose(p=bottom.p + np.array([0, 0, 0.08])))
steps = []
for _ in range(5):
    obs, _, _, _, info = env.step(np.zeros(7, np.float32))
    steps.append(bool(info["success"][0]))
out["apple"]["in_open_drawer"] = steps
print(json.dumps(out))
"""


@needs_assets
@pytest.mark.sim
def test_the_drawer_scenes_put_the_robot_at_simplers_pose_with_its_photo_and_judge_the_drawer():
    """Open and Close Drawer, and Apple Drawer's apple: episode 22 is SIMPLER's pose c1 (0.765, 0.222) with its
    own photo and the middle drawer; the cabinet renders in front of the photo; the close task's drawer starts
    (and, untouched, stays) open at 0.2, so neither task succeeds by standing still."""
    env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
    run = subprocess.run([sys.executable, "-c", DRAWER_CHECK], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    got = json.loads(run.stdout.strip().splitlines()[-1])
    for env_id, start in (("PCDGoogleOpenDrawer-v1", 0.0), ("PCDGoogleCloseDrawer-v1", 0.2)):
        g = got[env_id]
        assert g["drawer"] == "middle" and g["robot"] == pytest.approx([0.765, 0.222], abs=1e-3), g
        assert g["stage"] == "none" and g["photo_c1"] and g["background_is_photo"] and g["cabinet_pixels"] > 20_000
        assert g["qpos"] == pytest.approx(start, abs=0.01) and not g["success"]
    apple = got["apple"]  # Apple Drawer: the apple dropped onto the cabinet's top (0.878) at the grid's centre
    assert apple["robot"] == pytest.approx([0.652, 0.009], abs=1e-3) and apple["drawer"] == "top" and apple["photo_b0"]
    assert apple["apple"] == pytest.approx([-0.05, 0.03, 0.918], abs=0.01) and apple["pixels"] > 500
    assert not apple["success"] and apple["touches"] == 0
    assert apple["in_open_drawer"][:2] == [False, False] and all(apple["in_open_drawer"][2:])  # 3 touching steps


NEAR_CHECK = """
import json
import numpy as np
import gymnasium as gym
import mani_skill.envs  # noqa: F401
from workers.simulators import brdf_lut, google_robot, google_scenes  # noqa: F401  (registers the scene)

brdf_lut.install()
env = gym.make("PCDGoogleMoveNear-v1", obs_mode="rgb+segmentation", render_mode="rgb_array", sim_backend="cpu",
               render_backend="cpu", control_mode=google_robot.CONTROL_MODE, num_envs=1)
u = env.unwrapped
out = {}
for ep in (13, 59):
    obs, _ = env.reset(seed=0, options={"episode_id": ep})
    seg = obs["sensor_data"]["overhead_camera"]["segmentation"][0, ..., 0].numpy()
    obs, _, _, _, info = env.step(np.zeros(7, np.float32))
    out[ep] = dict(models=list(u.episode["models"]), swaps=u.swaps, source=u.source, target=u.target,
                   pixels={m: int(np.isin(seg, u.objs[m].per_scene_id.numpy()).sum()) for m in u.episode["models"]},
                   z={m: float(u.settled[m][0, 2]) for m in u.episode["models"]},
                   xy={m: [float(v) for v in u.objs[m].pose.p[0, :2]] for m in u.episode["models"]},
                   success=bool(info["success"][0]))
print(json.dumps(out))
"""


@needs_assets
@pytest.mark.sim
def test_move_near_draws_simplers_triplets_and_records_each_stand_in():
    """Episode 13: the triplet (7up can, apple, sponge), layout 0, source 7up can -> target sponge, every model
    drawn as SIMPLER's. Episode 59: (orange, Pepsi can, Red Bull can), whose Red Bull can has no visual in the
    lab's copy: the 7up can stands in, and the scene says so. Each object settles at its layout's spot, standing
    cans at their half height above the table."""
    env = {**os.environ, "MS_ASSET_DIR": str(SHARED)}
    run = subprocess.run([sys.executable, "-c", NEAR_CHECK], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    got = json.loads(run.stdout.strip().splitlines()[-1])
    first, last = got["13"], got["59"]
    assert first["models"] == ["baked_opened_7up_can", "baked_apple", "baked_sponge"] and first["swaps"] == {}
    assert (first["source"], first["target"]) == ("baked_opened_7up_can", "baked_sponge")
    assert first["xy"]["baked_apple"] == pytest.approx([-0.33, 0.34], abs=0.02)
    assert last["swaps"] == {"baked_opened_redbull_can": "baked_opened_7up_can"}
    assert last["models"] == ["orange", "baked_opened_pepsi_can", "baked_opened_7up_can"]
    assert (last["source"], last["target"]) == ("baked_opened_7up_can", "baked_opened_pepsi_can")
    for g in (first, last):
        assert all(n > 500 for n in g["pixels"].values()), g["pixels"]
        assert not g["success"]
    assert last["z"]["baked_opened_pepsi_can"] == pytest.approx(0.87 + 0.0615, abs=0.006)  # standing
