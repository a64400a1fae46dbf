"""Pick up the red cube (ManiSkill3 PickCube-v1 with a close camera and a lift success).

**Task:** grasp the red cube with the Panda arm and lift it.

**Randomizations** (PickCube-v1's): the cube's xy in [-0.1, 0.1]^2 on the table, its yaw uniform;
robot joint noise 0.02. The goal sphere of PickCube-v1 is hidden and unused.

**Success conditions:** the cube's bottom is more than 5 cm above the table (``lifted``). The trial
records any-step success (the episode ends at the first success) and final-step success.

**Camera:** one 128x128 RGB + segmentation camera placed close to the workspace
(eye [0.3, 0, 0.55], looking at [-0.03, 0, 0], fov 0.9) so the 4 cm cube spans ~50 px rather than
~14 px with PickCube-v1's default camera (small CNN policies learn far better from the close view).
"""

from __future__ import annotations

import numpy as np
from mani_skill.envs.tasks.tabletop.pick_cube import PickCubeEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils
from mani_skill.utils.registration import REGISTERED_ENVS, register_env

from workers.simulators.tasks import TASKS, TaskInfo

ENV_ID = "PCD-PickCubeLift-v1"
LIFT_HEIGHT = 0.05
CAMERA = dict(eye=[0.3, 0.0, 0.55], target=[-0.03, 0.0, 0.0], fov=0.9)


class PickCubeLiftEnv(PickCubeEnv):
    @property
    def _default_sensor_configs(self):
        pose = sapien_utils.look_at(eye=CAMERA["eye"], target=CAMERA["target"])
        return [CameraConfig("base_camera", pose, 128, 128, CAMERA["fov"], 0.01, 100)]

    def evaluate(self):
        info = super().evaluate()
        lifted = self.cube.pose.p[:, 2] - self.cube_half_size > LIFT_HEIGHT
        info["success"] = lifted
        info["lifted"] = lifted
        return info


if ENV_ID not in REGISTERED_ENVS:  # idempotent across re-imports (e.g. Ray workers)
    register_env(ENV_ID, max_episode_steps=50)(PickCubeLiftEnv)


def lift_expert(sim):
    """Time-indexed P-controller on the TCP (uses the true cube pose: experts may, policies may not).

    Hover 6 cm above the cube until t=8, descend until t=15, close until t=20, then lift.
    Action layout (pd_ee_delta_pose): [dx, dy, dz, drx, dry, drz, gripper], 1.0 = 10 cm.
    """
    env = sim.unwrapped

    def act(obs, t: int) -> np.ndarray:
        cube = env.cube.pose.p[0].cpu().numpy()
        tcp = env.agent.tcp.pose.p[0].cpu().numpy()
        target = cube.copy()
        gripper = 1.0
        if t < 8:
            target[2] = cube[2] + 0.06
        elif t < 15:
            target[2] = cube[2] - 0.003
        elif t < 20:
            target[2] = cube[2] - 0.003
            gripper = -1.0
        else:
            target[2] = 0.25
            gripper = -1.0
        action = np.zeros(7, dtype=np.float32)
        action[:3] = np.clip((target - tcp) / 0.1 * 1.5, -1.0, 1.0)
        action[6] = gripper
        return action

    return act


TASKS.register("pick_cube")(TaskInfo(
    name="pick_cube",
    env_id=ENV_ID,
    instruction="pick up the red cube",
    objects={"red cube": "cube"},
    max_steps=50,
    expert=lift_expert,
))

