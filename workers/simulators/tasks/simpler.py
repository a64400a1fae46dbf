"""ManiSkill3's SIMPLER / Bridge digital twins (WidowX), registered for users who supply the assets.

These scenes use scanned meshes and real-image overlays that ManiSkill downloads on demand. This
project never downloads: set MS_ASSET_DIR to a folder holding them (on a machine with network:
``python -m mani_skill.utils.download_asset bridge_v2_real2sim`` and ``... widowx250s``, then copy
the folder). Without them, ``check_assets`` fails at once naming what is missing, before any env
is made (so no interactive prompt and no hang). They have no scripted expert here: they evaluate
user-supplied policies.
"""

from __future__ import annotations

from workers.simulators.tasks import TASKS, TaskInfo

BRIDGE = {  # task name -> (env id, instruction, noun -> actor name, steps)
    "bridge_carrot_plate": ("PutCarrotOnPlateInScene-v1", "put carrot on plate",
                            {"carrot": "bridge_carrot_generated_modified",
                             "plate": "bridge_plate_objaverse_larger"}, 60),
    "bridge_eggplant_basket": ("PutEggplantInBasketScene-v1", "put eggplant into yellow basket",
                               {"eggplant": "eggplant"}, 120),
    "bridge_stack_cube": ("StackGreenCubeOnYellowCubeBakedTexInScene-v1", "stack the green block on the yellow block",
                          {"green block": "baked_green_cube_3cm", "yellow block": "baked_yellow_cube_3cm"}, 60),
    "bridge_spoon_towel": ("PutSpoonOnTableClothInScene-v1", "put the spoon on the towel",
                           {"spoon": "bridge_spoon_generated_modified", "towel": "table_cloth_generated_shorter"}, 60),
}
ROBOT_ASSETS = ("widowx250s",)


class AssetsMissingError(FileNotFoundError):
    """A task whose simulator assets are not under MS_ASSET_DIR."""


def missing_assets(env_id: str) -> list[str]:
    from mani_skill.utils import assets
    from mani_skill.utils.assets.data import expand_data_group_into_individual_data_source_ids

    ids = set(ROBOT_ASSETS)
    if env_id in assets.DATA_GROUPS:
        ids |= set(expand_data_group_into_individual_data_source_ids(env_id))
    return sorted(i for i in ids if i in assets.DATA_SOURCES and not assets.is_data_source_downloaded(i))


def check_assets(task: TaskInfo) -> None:
    if not task.needs_assets:
        return
    import os

    missing = missing_assets(task.env_id)
    if missing:
        where = os.environ.get("MS_ASSET_DIR", "~/.maniskill/data")
        raise AssetsMissingError(
            f"task {task.name} ({task.env_id}) needs ManiSkill assets that are not in MS_ASSET_DIR={where}: "
            f"{', '.join(missing)}. On a machine with network run "
            + " && ".join(f"python -m mani_skill.utils.download_asset {m} -y" for m in missing)
            + ", then copy that machine's asset folder here and point MS_ASSET_DIR at it.")


def _no_expert(sim):
    raise NotImplementedError(f"{sim.task.name} has no scripted expert: it evaluates user-supplied policies")


for _name, (_env, _instr, _objects, _steps) in BRIDGE.items():
    TASKS.register(_name)(TaskInfo(name=_name, env_id=_env, instruction=_instr, objects=_objects, max_steps=_steps,
                                   expert=_no_expert, camera="3rd_view_camera", robot="widowx",
                                   control_mode="arm_pd_ee_target_delta_pose_align2_gripper_pd_joint_pos",
                                   needs_assets=True))
