"""The files ManiSkill3's SIMPLER Bridge scenes read, per task, and the flat-table stand-in for a missing stage.

ManiSkill3 reads everything under ``$MS_ASSET_DIR/data`` (default ``~/.maniskill/data``):
``tasks/bridge_v2_real2sim_dataset/`` (object models, the real-photo overlays, the scanned stages) and
``robots/widowx/`` (the WidowX 250s description). ``asset_report(task)`` lists what one task needs, file by
file, as present, missing, or substitutable (the scanned table of the flat-table scenes).

The substitute: where ``stages/bridge_table_1_v1.glb`` is absent, the scene's table is a static box whose top
is at z = 0.87 (where the scanned table's surface is; objects rest at z ~ 0.8875 on it). The camera's image
does not show the stage, since SIMPLER's overlay replaces every background pixel with the real Bridge
photo, but the physics is the box's, not the scan's: every trial run on it records ``stage: substitute``.
The sink scene (the eggplant task) has no stand-in: its basin is part of the scan.
"""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass
from pathlib import Path

DATASET = Path("tasks/bridge_v2_real2sim_dataset")
STAGES = {"flat_table": "stages/bridge_table_1_v1.glb", "sink": "stages/bridge_table_1_v2.glb"}
OVERLAYS = {"flat_table": "real_inpainting/bridge_real_eval_1.png", "sink": "real_inpainting/bridge_sink.png"}
ROBOT = Path("robots/widowx/wx250s.urdf")
SUBSTITUTABLE = ("flat_table",)
# The substitute table in the stage builder's frame (ManiSkill places that builder at minus the scene offset
# (-2.0634, -2.8313, 0)): centred under the scene origin, 6 m square, 4 cm thick, top at z = 0.87.
BOX_CENTRE = (-2.0634, -2.8313, 0.85)
BOX_HALF_SIZE = (3.0, 3.0, 0.02)
DOWNLOAD = ("python -m mani_skill.utils.download_asset bridge_v2_real2sim -y && "
            "python -m mani_skill.utils.download_asset widowx250s -y")


def asset_root() -> Path:
    """The folder ManiSkill3 reads its assets from: ``$MS_ASSET_DIR/data`` (default ``~/.maniskill/data``).
    ManiSkill fixes it when it is first imported, so once it is, its own value is the truth."""

    if "mani_skill" in sys.modules:
        return Path(sys.modules["mani_skill"].ASSET_DIR)
    return Path(os.environ.get("MS_ASSET_DIR", os.path.join(os.path.expanduser("~"), ".maniskill"))) / "data"


@dataclass(frozen=True)
class AssetLine:
    what: str  # e.g. "carrot: visual mesh"
    path: Path
    state: str  # present | missing | substitute


def _model_files(root: Path, model: str) -> list[tuple[str, Path, bool]]:
    """A model's collision mesh and its visual (ManiSkill takes textured.obj, else .dae, else .glb)."""
    folder = root / DATASET / "custom" / "models" / model
    visuals = [folder / f"textured.{ext}" for ext in ("obj", "dae", "glb")]
    visual = next((v for v in visuals if v.exists()), visuals[-1])
    return [("collision mesh", folder / "collision.obj", (folder / "collision.obj").exists()),
            ("visual mesh", visual, visual.exists())]


def asset_report(models: dict[str, str], scene: str, root: Path | None = None) -> list[AssetLine]:
    """Every file a Bridge task reads: ``models`` (noun -> model id, the scene's own fixtures included),
    ``scene`` (flat_table | sink)."""
    root = root or asset_root()
    lines = [AssetLine("WidowX 250s description", root / ROBOT, "present" if (root / ROBOT).exists() else "missing")]
    overlay = root / DATASET / OVERLAYS[scene]
    lines.append(AssetLine("real-photo overlay", overlay, "present" if overlay.exists() else "missing"))
    stage = root / DATASET / STAGES[scene]
    lines.append(AssetLine(f"scanned stage ({scene})", stage, "present" if stage.exists()
                           else "substitute" if scene in SUBSTITUTABLE else "missing"))
    for noun, model in models.items():
        lines += [AssetLine(f"{noun}: {what}", path, "present" if ok else "missing")
                  for what, path, ok in _model_files(root, model)]
    return lines


def stage_substituted(scene: str, root: Path | None = None) -> bool:
    return not ((root or asset_root()) / DATASET / STAGES[scene]).exists() and scene in SUBSTITUTABLE


@contextlib.contextmanager
def substitute_missing_stage():
    """While ManiSkill loads a Bridge scene: a missing scanned stage is built as the flat box instead of failing
    to open the file (its collision and its visual; the overlay hides the visual)."""
    import sapien  # lazy: ManiSkill/SAPIEN, after the render env is set and only where a scene is built

    # lazy: ManiSkill/SAPIEN, after the render env is set and only where a scene is built
    from mani_skill.utils.building.actor_builder import ActorBuilder

    real_collision, real_visual = ActorBuilder.add_nonconvex_collision_from_file, ActorBuilder.add_visual_from_file

    def is_missing_stage(filename: str) -> bool:
        return Path(filename).as_posix().endswith(STAGES["flat_table"]) and not Path(filename).exists()

    def collision(self, filename, *args, **kwargs):
        if is_missing_stage(filename):
            return self.add_box_collision(pose=sapien.Pose(BOX_CENTRE), half_size=BOX_HALF_SIZE)
        return real_collision(self, filename, *args, **kwargs)

    def visual(self, filename, *args, **kwargs):
        if is_missing_stage(filename):
            return self.add_box_visual(pose=sapien.Pose(BOX_CENTRE), half_size=BOX_HALF_SIZE,
                                       material=sapien.render.RenderMaterial(base_color=[0.5, 0.45, 0.4, 1.0]))
        return real_visual(self, filename, *args, **kwargs)

    ActorBuilder.add_nonconvex_collision_from_file, ActorBuilder.add_visual_from_file = collision, visual
    try:
        yield
    finally:
        ActorBuilder.add_nonconvex_collision_from_file, ActorBuilder.add_visual_from_file = real_collision, real_visual


GRIPPER_LINKS = ("left_finger_link", "right_finger_link", "gripper_bar_link", "gripper_prop_link", "gripper_link",
                 "fingers_link", "ee_arm_link")
NO_COLLISION_BIT = 29  # a bit of SAPIEN's collision group 2: shapes sharing a set bit there never collide


def srdf_present(root: Path | None = None) -> bool:
    return ((root or asset_root()) / ROBOT.with_suffix(".srdf")).exists()


def free_the_gripper(robot) -> None:
    """The WidowX description here has no SRDF (the file that lists the link pairs a robot's own collisions
    skip), and without one the fingers jam against the gripper bar: measured, the finger joints stay at
    0.037 under a closing drive, with a 224 N s contact impulse on the bar. Where no ``wx250s.srdf`` lies
    beside the URDF, the gripper's own links stop colliding with each other (SAPIEN's collision group 2);
    they still collide with everything else. Trials record ``gripper: exclusions`` then."""
    for name in GRIPPER_LINKS:
        for body in robot.links_map[name]._bodies:
            for shape in body.collision_shapes:
                groups = shape.get_collision_groups()
                groups[2] |= 1 << NO_COLLISION_BIT
                shape.set_collision_groups(groups)
