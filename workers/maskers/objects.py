"""Objects to mask, from the instruction: templates per task kind (Track2Mask's first stage).

    >>> objects_from_instruction("put the red cube on the white plate")
    ('red cube', 'white plate')
    >>> current_subtask("put the red cube on the white plate, then put the blue cube in the brown bin", 1)
    ('blue cube', 'brown bin')

Long-horizon instructions ("A, then B") split into sub-tasks; each sub-task's objects are masked
while it is the current one (the paper's rule for its drawer tasks).
"""

from __future__ import annotations

import re

_ARTICLE = r"(?:the |a |an )?"
TEMPLATES: tuple[tuple[str, re.Pattern], ...] = tuple((name, re.compile(pattern)) for name, pattern in (
    ("put_on", rf"^(?:put|place) {_ARTICLE}(.+?) (?:on|onto|on top of) {_ARTICLE}(.+)$"),
    ("put_in", rf"^(?:put|place|drop) {_ARTICLE}(.+?) (?:in|into|inside) {_ARTICLE}(.+)$"),
    ("stack", rf"^stack {_ARTICLE}(.+?) on {_ARTICLE}(.+)$"),
    ("move_near", rf"^move {_ARTICLE}(.+?) (?:near|next to|close to) {_ARTICLE}(.+)$"),
    ("drawer", r"^(?:open|close) (?:the )?(top|middle|bottom) drawer$"),
    ("pick", rf"^(?:pick up|pick|grasp|lift) {_ARTICLE}(.+)$"),
))


class NoTemplateError(ValueError):
    """No template matches the instruction: say which objects to mask explicitly."""


def split_subtasks(instruction: str) -> list[str]:
    parts = re.split(r",? then |; ", instruction.strip().lower().rstrip("."))
    return [p.strip() for p in parts if p.strip()]


def objects_from_instruction(instruction: str) -> tuple[str, ...]:
    """Every object the instruction names, over all its sub-tasks, in order of mention."""
    seen: list[str] = []
    for part in split_subtasks(instruction):
        for noun in _match(part):
            if noun not in seen:
                seen.append(noun)
    return tuple(seen)


def current_subtask(instruction: str, index: int) -> tuple[str, ...]:
    parts = split_subtasks(instruction)
    return _match(parts[min(index, len(parts) - 1)])


def _match(text: str) -> tuple[str, ...]:
    for name, pattern in TEMPLATES:
        m = pattern.match(text)
        if m:
            return (f"{m.group(1)} drawer",) if name == "drawer" else tuple(g.strip() for g in m.groups())
    raise NoTemplateError(f"no template matches {text!r}; known forms: put X on Y, put X in Y, stack X on Y, "
                          "move X near Y, open/close the top|middle|bottom drawer, pick up X")
