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

from workers.simulators.tasks import TASKS, TaskInfo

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
    from workers.simulators.bridge_assets import asset_report

    return asset_report(task_models(task), BRIDGE[task.name][4], root)


def check_assets(task: TaskInfo) -> None:
    """Raises AssetsMissingError naming every missing file (a missing flat-table stage is substituted, not
    missing), before any env is made: no download prompt, no hang."""
    if not task.needs_assets:
        return
    from workers.simulators.bridge_assets import DOWNLOAD, asset_root

    missing = [line for line in report(task) if line.state == "missing"]
    if missing:
        raise AssetsMissingError(
            f"task {task.name} ({task.env_id}) needs ManiSkill assets that are not under {asset_root()} "
            f"(MS_ASSET_DIR={os.environ.get('MS_ASSET_DIR', '~/.maniskill')}): "
            + "; ".join(f"{m.what} ({m.path})" for m in missing)
            + f". On a machine with network run `{DOWNLOAD}`, then copy that machine's asset folder here and "
              "point MS_ASSET_DIR at it (`pcd assets check` lists every file).")


def stage_of(task: TaskInfo) -> str | None:
    """``scanned`` or ``substitute`` (the flat box, bridge_assets) for a Bridge task; None for the others."""
    if task.name not in BRIDGE:
        return None
    from workers.simulators.bridge_assets import stage_substituted

    return "substitute" if stage_substituted(BRIDGE[task.name][4]) else "scanned"


def check_lines(names: list[str] | None = None, root=None) -> tuple[list[str], bool]:
    """`pcd assets check`: per asset task, every file it reads (under ``root``, default ManiSkill's asset
    folder) and a verdict; returns (lines, every task asked for can run)."""
    from workers.simulators.bridge_assets import DOWNLOAD, asset_root
    from workers.simulators.tasks import load_tasks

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


def _no_expert(sim):
    raise NotImplementedError(f"{sim.task.name} has no scripted expert: it evaluates user-supplied policies")


for _name, (_env, _instr, _objects, _steps, _scene) in BRIDGE.items():
    TASKS.register(_name)(TaskInfo(name=_name, env_id=_env, instruction=_instr, objects=_objects, max_steps=_steps,
                                   expert=_no_expert, camera="3rd_view_camera", robot="widowx",
                                   control_mode="arm_pd_ee_target_delta_pose_align2_gripper_pd_joint_pos",
                                   needs_assets=True, native_camera=True))
