"""Task registry. Each task module registers a ManiSkill env id and a ``TaskInfo``.

Modules are listed here explicitly (no import magic): add yours to ``_TASK_MODULES``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field

from workers.registry import Registry
from workers.simulators.tasks.cards import CARDS


@dataclass(frozen=True)
class TaskInfo:
    """``objects``: instruction noun -> ManiSkill actor name (what Track2Mask must mask)."""

    name: str
    env_id: str
    instruction: str
    objects: dict[str, str]
    max_steps: int
    expert: Callable  # expert(sim) -> callable(obs, t) -> action
    env_kwargs: dict = field(default_factory=dict)
    subtasks: tuple[tuple[str, ...], ...] = ()  # per stage, the nouns to mask (long-horizon tasks)
    camera: str = "base_camera"  # the policy's main view (and the one masks and recordings start from)
    extra_cameras: tuple[str, ...] = ()  # further views (e.g. the wrist's "hand_camera"), multi-view policies
    robot: str = "panda"
    control_mode: str = "pd_ee_delta_pose"
    native_camera: bool = False  # render at the camera's own size (SIMPLER's 640x480); policies get it resized
    action_scale: float = 1.0  # the largest per-step translation an action takes (SIMPLER's are metres)
    reset_options: Callable | None = None  # (env, seed) -> the env's reset options (SIMPLER: its episode id)

    @property
    def shifts(self) -> str | None:
        """The scene shifts the task takes: "tabletop", "bridge" or None (its card, tasks/cards.py)."""
        return CARDS[self.name].shifts

    @property
    def needs_assets(self) -> bool:
        """Whether it runs on downloaded ManiSkill assets (its card; user-supplied, see tasks/simpler.py)."""
        return CARDS[self.name].assets is not None

    @property
    def task_objects(self) -> tuple[str, ...]:
        return tuple(self.objects)

    @property
    def cameras(self) -> tuple[str, ...]:
        return (self.camera, *self.extra_cameras)


TASKS: Registry[TaskInfo] = Registry("task")

_TASK_MODULES = ("workers.simulators.tasks.pick_cube", "workers.simulators.tasks.tabletop_tasks",
                 "workers.simulators.tasks.simpler")


def offline_tasks() -> list[str]:
    """Tasks that run without downloaded assets (what the tests and the shipped configs use)."""
    return [n for n in load_tasks().names() if not TASKS.get(n).needs_assets]


def load_tasks() -> Registry[TaskInfo]:
    """Import the task modules (they need mani_skill, so this is explicit, not at package import)."""
    for module in _TASK_MODULES:
        importlib.import_module(module)
    return TASKS
