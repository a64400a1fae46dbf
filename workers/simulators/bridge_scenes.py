"""Scene shifts for SIMPLER's Bridge scenes: lighting, distractor objects, the other real photo behind the
table, and object placement outside the scenes' own grid.

Each shift is data (``BRIDGE_SHIFT_TABLE``: name -> (what it changes, its factors)). ManiSkill3's Bridge envs
take no shift, so ``ensure_registered`` registers, once per process and only when a Bridge scene is built, a
subclass of each (``PCD-<env id>``) that takes ``shift=<name>`` and applies its factors:

- ``light``: every light of the scene scaled by this factor (objects and robot are lit by them; the photo
  behind them is not);
- ``distractors``: how many of the shipped Bridge models the task does not use stand beside its objects
  (never masked: they are not task objects);
- ``overlay``: the real photo of the other Bridge scene (``sink``) behind the flat table;
- ``spread``: the scene's grid of object placements scaled about its centre (1.5: every placement lies
  outside the positions the scene's own episodes use).
"""

from __future__ import annotations

from workers.simulators.bridge_assets import DATASET, OVERLAYS, asset_root

BRIDGE_SHIFT_TABLE: dict[str, tuple[str, dict]] = {
    "bridge_dim": ("every light at 40%", {"light": 0.4}),
    "bridge_bright": ("every light at 180%", {"light": 1.8}),
    "bridge_distractors": ("two shipped Bridge models the task does not use, beside its objects",
                           {"distractors": 2}),
    "bridge_other_photo": ("the sink scene's real photo behind the flat table", {"overlay": "sink"}),
    "bridge_off_grid": ("object placements spread 1.5x about the grid's centre: outside every trained position",
                        {"spread": 1.5}),
}
BRIDGE_SHIFTS = ("train", *BRIDGE_SHIFT_TABLE)
# Models a scene may borrow as distractors (shipped with the Bridge assets, visual mesh included)
DISTRACTOR_MODELS = ("bridge_spoon_generated_modified", "baked_green_cube_3cm", "bridge_carrot_generated_modified",
                     "baked_yellow_cube_3cm", "table_cloth_generated_shorter")
# Where distractors stand, relative to the grid's centre (x, y in metres), beside the task objects' positions
DISTRACTOR_SPOTS = ((0.02, 0.19), (0.02, -0.19))
PREFIX = "PCD-"


def factors(shift: str) -> dict:
    if shift == "train":
        return {}
    if shift not in BRIDGE_SHIFT_TABLE:
        raise ValueError(f"unknown Bridge scene shift '{shift}' (choices: {', '.join(BRIDGE_SHIFTS)})")
    return dict(BRIDGE_SHIFT_TABLE[shift][1])


def distractors_for(used: list[str], n: int, known) -> list[str]:
    """The first ``n`` distractor models that are not the task's own and that the scene's model list
    (``known``: its MODEL_JSON) describes."""
    return [m for m in DISTRACTOR_MODELS if m not in used and m in known][:n]


def table_markdown() -> str:
    rows = [f"| `{name}` | {what} | {', '.join(f'{k}={v}' for k, v in f.items())} |"
            for name, (what, f) in BRIDGE_SHIFT_TABLE.items()]
    return "| shift | what changes | factors |\n| --- | --- | --- |\n" + "\n".join(rows)


_REGISTERED: set[str] = set()


def ensure_registered(env_id: str) -> str:
    """Register the shift-taking subclass of ManiSkill's ``env_id`` (once per process); returns its id."""
    uid = PREFIX + env_id
    if uid in _REGISTERED:
        return uid
    import gymnasium as gym  # lazy: ManiSkill/SAPIEN, after the render env is set and only where a scene is built
    import mani_skill.envs  # noqa: F401  (registers ManiSkill's envs)

    # lazy: ManiSkill/SAPIEN, after the render env is set and only where a scene is built
    from mani_skill.utils.registration import REGISTERED_ENVS, register_env

    base = REGISTERED_ENVS[env_id]
    register_env(uid, max_episode_steps=base.max_episode_steps, override=True)(_shifted(base.cls))
    gym.spec(uid)  # registered with gymnasium too
    _REGISTERED.add(uid)
    return uid


def _shifted(base: type) -> type:
    return type(f"Shifted{base.__name__}", (ShiftMixin, base), {})


class ShiftMixin:
    """Goes before a ManiSkill Bridge env class in a subclass's bases: takes ``shift=<name>`` and applies its
    factors (module docstring)."""

    def __init__(self, *args, shift: str = "train", **kwargs):
        self.pcd_shift = factors(shift)
        self._photo = None
        self.distractors: dict[str, object] = {}
        # ManiSkill keeps the loaded background photos in a dict on the class (BaseDigitalTwinEnv's
        # ``_rgb_overlay_images = dict()``), shared by every env of the process: the last env built set the
        # photo behind every other one (an `other_photo` env put the sink behind the flat-table scenes, and a
        # later flat-table env the flat table behind the `other_photo` one). Each env keeps its own.
        self._rgb_overlay_images = {}
        super().__init__(*args, **kwargs)
        spread = self.pcd_shift.get("spread")
        if spread:  # every later reset draws from the spread grid
            xy = self.xyz_configs[..., :2]
            centre = xy.reshape(-1, 2).mean(0)
            self.xyz_configs[..., :2] = centre + spread * (xy - centre)

    # the photo behind the table: the base class sets it in its constructor; the shift's wins
    @property
    def rgb_overlay_paths(self):
        overlay = getattr(self, "pcd_shift", {}).get("overlay")
        if overlay is None or self._photo is None:
            return self._photo

        return {camera: str(asset_root() / DATASET / OVERLAYS[overlay]) for camera in self._photo}

    @rgb_overlay_paths.setter
    def rgb_overlay_paths(self, value):
        self._photo = value

    def _load_lighting(self, options: dict):
        factor = self.pcd_shift.get("light", 1.0)
        if factor == 1.0:
            return super()._load_lighting(options)
        scene = self.scene
        ambient, directional = scene.set_ambient_light, scene.add_directional_light
        scene.set_ambient_light = lambda color, *a, **k: ambient([factor * c for c in color], *a, **k)
        scene.add_directional_light = lambda direction, color, *a, **k: directional(
            direction, [factor * c for c in color], *a, **k)
        try:
            return super()._load_lighting(options)
        finally:
            del scene.set_ambient_light, scene.add_directional_light

    def _load_scene(self, options: dict):
        import sapien  # lazy: ManiSkill/SAPIEN, after the render env is set and only where a scene is built

        super()._load_scene(options)
        for model in distractors_for(list(self.obj_names), self.pcd_shift.get("distractors", 0), self.model_db):
            actor = self._build_actor_helper(model, initial_pose=sapien.Pose([0, 0, 2]))
            self.remove_object_from_greenscreen(actor)  # drawn over the photo, like the task's objects
            self.distractors[model] = actor

    def _initialize_episode(self, env_idx, options: dict):
        """Distractors first, at their spots just above the table; the base class then places the task's
        objects and lets everything settle together."""
        import sapien  # lazy: ManiSkill/SAPIEN, after the render env is set and only where a scene is built
        import torch  # lazy: torch (seconds to import) only where tensors are made

        centre = self.xyz_configs[..., :2].reshape(-1, 2).mean(0).cpu().numpy()
        z = float(self.xyz_configs[..., 2].max()) + 0.01
        for (dx, dy), actor in zip(DISTRACTOR_SPOTS, self.distractors.values(), strict=False):
            actor.set_pose(sapien.Pose([float(centre[0] + dx), float(centre[1] + dy), z]))
            actor.set_linear_velocity(torch.zeros(3))
            actor.set_angular_velocity(torch.zeros(3))
        super()._initialize_episode(env_idx, options)
