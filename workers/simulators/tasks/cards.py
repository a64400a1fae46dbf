"""What the orchestrator reads about a task without importing its simulator (validating a config never imports
ManiSkill): the scene shifts it takes and the downloaded assets it needs. A task's ``TaskInfo`` reads its card,
so this is the one place those facts are written; a test checks that every registered task has a card and every
card a task.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TaskCard:
    # which scene shifts the task takes: "tabletop" (workers.simulators.scenes), "bridge" (SIMPLER's,
    # workers.simulators.bridge_scenes), None: none
    shifts: str | None = None
    # downloaded ManiSkill assets the task needs (MS_ASSET_DIR; tasks/simpler.py checks them), None: none
    assets: str | None = None


_TABLETOP, _BRIDGE = TaskCard("tabletop"), TaskCard("bridge", assets="simpler_bridge")
CARDS: dict[str, TaskCard] = {
    "pick_cube": TaskCard(),
    **dict.fromkeys(("move_near", "move_near_wrist", "stack_cube", "put_on_plate", "put_in_bin", "two_stage"),
                    _TABLETOP),
    **dict.fromkeys(("bridge_carrot_plate", "bridge_eggplant_basket", "bridge_stack_cube", "bridge_spoon_towel"),
                    _BRIDGE),
}


def card(task: str) -> TaskCard:
    return CARDS[task]
