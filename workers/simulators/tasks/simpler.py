"""ManiSkill3's SIMPLER / Bridge digital twins (WidowX), registered for users who supply the assets.

These scenes use object models, real-photo overlays and scanned stages that ManiSkill downloads on demand.
This project never downloads: set MS_ASSET_DIR to a folder holding them (on a machine with network:
``python -m mani_skill.utils.download_asset bridge_v2_real2sim`` and ``... widowx250s``, then copy
the folder). ``check_assets`` fails at once naming every missing file, before any env is made (no
interactive prompt, no hang); a missing flat-table stage is substituted (workers/simulators/bridge_assets.py)
and every trial on it says so. The camera is SIMPLER's own (3rd_view_camera, 640x480, the real photo
overlaid); policies see the frame resized to their input, maskers the full frame.
"""

from __future__ import annotations

import os

import numpy as np

from workers.provenance import assets_hash as hash_files
from workers.simulators.bridge_assets import DOWNLOAD, asset_report, asset_root, stage_substituted
from workers.simulators.tasks import TASKS, TaskInfo, load_tasks

BRIDGE = {  # task name -> (env id, instruction, noun -> actor name, steps, scene)
    "bridge_carrot_plate": ("PutCarrotOnPlateInScene-v1", "put carrot on plate",
                            {"carrot": "bridge_carrot_generated_modified",
                             "plate": "bridge_plate_objaverse_larger"}, 60, "flat_table"),
    "bridge_eggplant_basket": ("PutEggplantInBasketScene-v1", "put eggplant into yellow basket",
                               {"eggplant": "eggplant"}, 120, "sink"),
    "bridge_stack_cube": ("StackGreenCubeOnYellowCubeBakedTexInScene-v1", "stack the green block on the yellow block",
                          {"green block": "baked_green_cube_3cm", "yellow block": "baked_yellow_cube_3cm"}, 60,
                          "flat_table"),
    "bridge_spoon_towel": ("PutSpoonOnTableClothInScene-v1", "put the spoon on the towel",
                           {"spoon": "bridge_spoon_generated_modified", "towel": "table_cloth_generated_shorter"}, 60,
                           "flat_table"),
}
FIXTURES = {"sink": {"sink": "sink"}}  # models a scene loads besides the task's objects


class AssetsMissingError(FileNotFoundError):
    """A task whose simulator assets are not under MS_ASSET_DIR."""


def task_models(task: TaskInfo) -> dict[str, str]:
    """noun -> model id of every object model the task's scene loads (its objects and the scene's fixtures)."""
    return {**task.objects, **FIXTURES.get(BRIDGE[task.name][4], {})}


def report(task: TaskInfo, root=None) -> list:
    """Every file the task reads under ``root`` (default: ManiSkill's asset folder): present, missing, or
    substitute (bridge_assets.asset_report)."""

    return asset_report(task_models(task), BRIDGE[task.name][4], root)


def check_assets(task: TaskInfo) -> None:
    """Raises AssetsMissingError naming every missing file (a missing flat-table stage is substituted, not
    missing), before any env is made: no download prompt, no hang."""
    if not task.needs_assets:
        return

    missing = [line for line in report(task) if line.state == "missing"]
    if missing:
        raise AssetsMissingError(
            f"task {task.name} ({task.env_id}) needs ManiSkill assets that are not under {asset_root()} "
            f"(MS_ASSET_DIR={os.environ.get('MS_ASSET_DIR', '~/.maniskill')}): "
            + "; ".join(f"{m.what} ({m.path})" for m in missing)
            + f". On a machine with network run `{DOWNLOAD}`, then copy that machine's asset folder here and "
              "point MS_ASSET_DIR at it (`pcd assets check` lists every file).")


def assets_hash(task: TaskInfo) -> str | None:
    """The provenance hash of every file the task reads (workers.provenance); None for tasks on no assets."""
    if not task.needs_assets:
        return None

    return hash_files([line.path for line in report(task)], asset_root())


def stage_of(task: TaskInfo) -> str | None:
    """``scanned`` or ``substitute`` (the flat box, bridge_assets) for a Bridge task; None for the others."""
    if task.name not in BRIDGE:
        return None

    return "substitute" if stage_substituted(BRIDGE[task.name][4]) else "scanned"


def check_lines(names: list[str] | None = None, root=None) -> tuple[list[str], bool]:
    """`pcd assets check`: per asset task, every file it reads (under ``root``, default ManiSkill's asset
    folder) and a verdict; returns (lines, every task asked for can run)."""

    tasks = load_tasks()
    wanted = names or [n for n in tasks.names() if tasks.get(n).needs_assets]
    where = f"{root}" if root else f"{asset_root()} (MS_ASSET_DIR={os.environ.get('MS_ASSET_DIR', 'unset')})"
    lines, runnable, short = [f"asset folder: {where}"], True, False
    for name in wanted:
        task = tasks.get(name)  # an unknown name: KeyError naming the choices (exit 2)
        if not task.needs_assets:
            lines.append(f"{name}: needs no downloaded assets")
            continue
        rows = report(task, root)
        missing = [r for r in rows if r.state == "missing"]
        substitute = any(r.state == "substitute" for r in rows)
        verdict = (f"cannot run: {len(missing)} file(s) missing" if missing else
                   "runs on the flat stand-in for the scanned stage (its trials record stage: substitute)"
                   if substitute else "runs")
        lines.append(f"{name} ({task.env_id}): {verdict}")
        lines += [f"  {r.state:<10} {r.what}: {r.path}" for r in rows]
        runnable &= not missing
        short |= bool(missing) or substitute
    if short:
        lines.append(f"the complete set, on a machine with network: {DOWNLOAD}; then copy that machine's asset "
                     "folder here and point MS_ASSET_DIR at it")
    return lines, runnable


# The WidowX expert's phases: (goal object, height above it, gripper (+1 open, -1 closed), min steps,
# max steps, distance at which the phase is done (None: it runs its max)); heights in metres on the TCP
PHASES = (("source", 0.07, 1.0, 6, 15, 0.01),  # hover, turning the fingers across the object's long axis
          ("source", 0.0, 1.0, 2, 10, 0.008),  # descend to the object's centre
          ("source", 0.0, -1.0, 4, 4, None),  # close
          ("source", 0.10, -1.0, 3, 8, 0.015),  # lift
          ("target", 0.10, -1.0, 3, 15, 0.015),  # carry
          ("target", 0.045, -1.0, 2, 6, 0.01),  # lower onto the target
          ("target", 0.045, 1.0, 4, 4, None),  # release
          ("target", 0.12, 1.0, 10**6, 10**6, None))  # back off and hold
STEP_M = 0.03  # the largest translation the expert asks for in one step (5 Hz control)
# Where along the source's long axis the fingers close (m from its origin): the spoon's handle is narrower
# than the closed fingers (3 cm apart), so they pinch its bowl; measured, 3 of 3 lifts vs 2 of 6 at 0
GRASP_OFFSET = {"bridge_spoon_towel": 0.035}


def _half_turn(a: float) -> float:
    """An angle folded into [-pi/2, pi/2): a parallel gripper is the same after half a turn."""
    return (a + np.pi / 2) % np.pi - np.pi / 2


def bridge_expert(sim):
    """A waypoint pick-and-place on the true object poses for SIMPLER's WidowX (``PHASES``). It steers the
    arm controller's own target (which accumulates every executed delta, the recorder's noise included), so
    a noisy step is corrected on the next one; it first turns the fingers to close across the source's long
    axis (the carrot is 11.5 cm long and 3.2 cm wide: along it the fingers land on top)."""
    env = sim.unwrapped
    robot, names = env.agent.robot, env.obj_names
    source, target = env.objs[names[0]], env.objs[names[1]]
    arm = env.agent.controller.controllers["arm"]
    root = robot.pose.to_transformation_matrix()[0].numpy()
    tcp = robot.links_map["ee_gripper_link"]
    left, right = (robot.links_map[f"{s}_finger_link"].pose.p[0].numpy() for s in ("left", "right"))
    long_axis = source.pose.to_transformation_matrix()[0, :3, 0].numpy()
    closing = left - right
    turn = _half_turn(np.arctan2(long_axis[1], long_axis[0]) + np.pi / 2 - np.arctan2(closing[1], closing[0]))
    state = {"phase": 0, "k": 0, "turned": 0.0}

    grip_at = GRASP_OFFSET.get(sim.task.name, 0.0)

    def goal(phase: int) -> np.ndarray:
        which, dz = PHASES[phase][:2]
        if which == "source":  # along the long axis, where the object is wide enough to pinch
            axis = source.pose.to_transformation_matrix()[0, :3, 0].numpy()
            return source.pose.p[0].numpy() + grip_at * axis + [0.0, 0.0, dz]
        return target.pose.p[0].numpy() + [0.0, 0.0, dz]

    def act(obs, t: int) -> np.ndarray:
        here = tcp.pose.p[0].numpy()
        _, _, grip, k_min, k_max, tol = PHASES[state["phase"]]
        near = tol is not None and np.linalg.norm(goal(state["phase"]) - here) < tol
        if state["k"] >= k_max or (state["k"] >= k_min and near):
            state["phase"], state["k"] = min(state["phase"] + 1, len(PHASES) - 1), 0
            grip = PHASES[state["phase"]][2]
        state["k"] += 1
        aim = root[:3, :3] @ arm._target_pose.p[0].numpy() + root[:3, 3]  # the controller's target, world frame
        step = np.clip(goal(state["phase"]) - aim, -STEP_M, STEP_M)
        yaw = float(np.clip(turn - state["turned"], -0.3, 0.3)) if state["phase"] == 0 else 0.0
        state["turned"] += yaw
        return np.concatenate([root[:3, :3].T @ step, [0.0, 0.0, yaw], [grip]]).astype(np.float32)

    return act


def simpler_episode(env, seed: int) -> dict:
    """Seed k is SIMPLER's episode k mod the grid's size (24 placements per task: seeds 0-23 are SIMPLER's own
    evaluation set, and 100 seeds visit every placement 4 or 5 times, not at random)."""
    return {"episode_id": int(seed) % (len(env.xyz_configs) * len(env.quat_configs))}


for _name, (_env, _instr, _objects, _steps, _scene) in BRIDGE.items():
    TASKS.register(_name)(TaskInfo(name=_name, env_id=_env, instruction=_instr, objects=_objects, max_steps=_steps,
                                   expert=bridge_expert, camera="3rd_view_camera", robot="widowx",
                                   control_mode="arm_pd_ee_target_delta_pose_align2_gripper_pd_joint_pos",
                                   native_camera=True, action_scale=STEP_M,
                                   reset_options=simpler_episode))
