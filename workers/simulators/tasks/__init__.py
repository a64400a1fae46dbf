"""Task registry. Each task module registers a ManiSkill env id and a ``TaskInfo``.

Modules are listed here explicitly (no import magic): add yours to ``_TASK_MODULES``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from workers.registry import Registry


@dataclass(frozen=True)
class TaskInfo:
    """``objects``: instruction noun -> ManiSkill actor name (what Track2Mask must mask)."""

    name: str
    env_id: str
    instruction: str
    objects: dict[str, str]
    max_steps: int
    expert: Callable  # expert(sim) -> callable(obs, t) -> action

    @property
    def task_objects(self) -> tuple[str, ...]:
        return tuple(self.objects)


TASKS: Registry[TaskInfo] = Registry("task")

_TASK_MODULES = ("workers.simulators.tasks.pick_cube",)


def load_tasks() -> Registry[TaskInfo]:
    """Import the task modules (they need mani_skill, so this is explicit, not at package import)."""
    for module in _TASK_MODULES:
        importlib.import_module(module)
    return TASKS
