"""The tabletop task suite: layouts for TabletopEnv, a waypoint expert, and the TaskInfo entries.

| task | instruction | task objects | stages |
| --- | --- | --- | --- |
| move_near | move the red cube near the green cube | red cube, green cube | near |
| stack_cube | stack the red cube on the green cube | red cube, green cube | on |
| put_on_plate | put the red cube on the white plate | red cube, white plate | on |
| put_in_bin | put the red cube in the brown bin | red cube, brown bin | in |
| two_stage | put the red cube on the white plate, then put the blue cube in the brown bin | all four | on, in |

Each task runs in the training distribution or any shift of ``workers.simulators.scenes``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from mani_skill.utils.registration import REGISTERED_ENVS, register_env

from workers.simulators.tasks import TASKS, TaskInfo
from workers.simulators.tasks.tabletop import LAYOUTS, ObjectDef, Stage, TabletopEnv

ENV_ID = "PCD-Tabletop-v1"
STAGE_STEPS = 50
RED = ObjectDef("red_cube", "cube", 0.02, "red")
GREEN = ObjectDef("green_cube", "cube", 0.025, "green")
BLUE = ObjectDef("blue_cube", "cube", 0.02, "blue")
PLATE = ObjectDef("plate", "plate", 0.06, "white")
BIN = ObjectDef("bin", "bin", 0.05, "brown")
NOUNS = {"red_cube": "red cube", "green_cube": "green cube", "blue_cube": "blue cube", "plate": "white plate",
         "bin": "brown bin"}

if ENV_ID not in REGISTERED_ENVS:
    register_env(ENV_ID, max_episode_steps=None)(TabletopEnv)


def waypoint_expert(sim):
    """Time-indexed pick-and-place per stage (50 steps each) on the TCP, with the true object poses
    (``expert_action`` gives the action; the synthetic control policy calls it with detected ones)."""
    env = sim.unwrapped

    def act(obs, t: int) -> np.ndarray:
        k, tau = divmod(t, STAGE_STEPS)
        stage = env.stages[min(k, len(env.stages) - 1)]
        obj = env.actors[stage.pick].pose.p[0].cpu().numpy()
        tgt = env.actors[stage.place].pose.p[0].cpu().numpy()
        tcp = env.agent.tcp.pose.p[0].cpu().numpy()
        return expert_action(tau, tcp, obj, place_point(env, stage, tgt), done=k >= len(env.stages))

    return act


def expert_action(tau: int, tcp: np.ndarray, obj: np.ndarray | None, place: np.ndarray,
                  done: bool = False) -> np.ndarray:
    """The expert's action at step ``tau`` of a stage: move the TCP toward the phase's goal (gain 1.5 per
    10 cm, clipped to the action box) with the phase's gripper command. Phases: hover (0-7), descend
    (8-14), close (15-19), lift (20-26), carry (27-36), lower (37-41), open (42-45), retreat (46-49);
    ``done``: every stage is over, stay clear. ``obj`` (the picked object's xyz) is read before step 20
    only. ``near`` places 7 cm from the target, toward the robot (8.5 cm with the wrist camera, whose
    mount would otherwise knock the target over): see ``place_point``."""
    grip = 1.0
    if done:
        goal = np.array([tcp[0], tcp[1], 0.2])
    elif tau < 8:
        goal = obj + [0, 0, 0.08]
    elif tau < 15:
        goal = obj - [0, 0, 0.003]
    elif tau < 20:
        goal, grip = obj - [0, 0, 0.003], -1.0
    elif tau < 27:
        goal, grip = np.array([tcp[0], tcp[1], 0.16]), -1.0
    elif tau < 37:
        goal, grip = np.array([place[0], place[1], 0.16]), -1.0
    elif tau < 42:
        goal, grip = place, -1.0
    elif tau < 46:
        goal = place
    else:
        goal = np.array([tcp[0], tcp[1], 0.16])
    action = np.zeros(7, dtype=np.float32)
    action[:3] = np.clip((goal - tcp) / 0.1 * 1.5, -1.0, 1.0)
    action[6] = grip
    return action


def place_point(env, stage: Stage, tgt: np.ndarray) -> np.ndarray:
    """Where the expert releases the picked object, for a place target at ``tgt`` (xyz)."""
    half = env.objects_def[stage.pick].size
    place = np.array(tgt, dtype=np.float64)
    if stage.relation == "near":  # on the robot's side: the opening fingers (along y) stay clear
        place[0] -= env.near_offset
        place[2] = half + 0.01
    elif stage.relation == "on":
        target = env.objects_def[stage.place]
        place[2] = tgt[2] + (target.size if target.shape == "cube" else 0.005) + half + 0.012
    else:
        place[2] = 0.06
    return place


def _task(name, instruction, layout, objects, stages, wrist: bool = False):
    """A tabletop task; ``wrist`` also registers ``<name>_wrist``: the same task seen by the base
    camera and the panda_wristcam's hand camera (multi-view policies)."""
    LAYOUTS.register(layout)((objects, stages))
    nouns = {NOUNS[o.name]: o.name for o in objects}
    subtasks = tuple(tuple(NOUNS[n] for n in (s.pick, s.place)) for s in stages)
    info = TaskInfo(name=name, env_id=ENV_ID, instruction=instruction, objects=nouns,
                    max_steps=STAGE_STEPS * len(stages) + 10, expert=waypoint_expert,
                    env_kwargs={"layout": layout}, subtasks=subtasks)
    TASKS.register(name)(info)
    if wrist:
        TASKS.register(f"{name}_wrist")(replace(info, name=f"{name}_wrist", robot="panda_wristcam",
                                                extra_cameras=("hand_camera",),
                                                env_kwargs={"layout": layout, "robot": "panda_wristcam"}))


_task("move_near", "move the red cube near the green cube", "move_near", (RED, GREEN),
      (Stage("red_cube", "green_cube", "near"),), wrist=True)
_task("stack_cube", "stack the red cube on the green cube", "stack_cube", (RED, GREEN),
      (Stage("red_cube", "green_cube", "on"),))
_task("put_on_plate", "put the red cube on the white plate", "put_on_plate", (RED, PLATE),
      (Stage("red_cube", "plate", "on"),))
_task("put_in_bin", "put the red cube in the brown bin", "put_in_bin", (RED, BIN),
      (Stage("red_cube", "bin", "in"),))
_task("two_stage", "put the red cube on the white plate, then put the blue cube in the brown bin", "two_stage",
      (RED, PLATE, BLUE, BIN), (Stage("red_cube", "plate", "on"), Stage("blue_cube", "bin", "in")))
