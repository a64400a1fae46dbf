"""Explicit registries: a dict filled by a decorator, loud on duplicates, helpful on misses.

>>> inpainters = Registry("inpainter")
>>> @inpainters.register("telea")
... def telea(): ...
>>> inpainters.get("tela")
Traceback (most recent call last):
...
KeyError: "unknown inpainter 'tela'; did you mean 'telea'? (choices: telea)"
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from typing import Generic, TypeVar

T = TypeVar("T")


def did_you_mean(value: str, choices) -> str:
    """"; did you mean 'x'?" for the closest choice (difflib), or "" when none is close: the one home of
    the hint every unknown-name error carries."""
    close = difflib.get_close_matches(value, list(choices), n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


class Registry(Generic[T]):
    """Names -> items, and what each item can do (``capabilities``: keywords given at registration, so the
    orchestrator reads a unit's needs from the unit's own entry and keeps no copy)."""

    def __init__(self, kind: str):
        self.kind = kind
        self._items: dict[str, T] = {}
        self._capabilities: dict[str, dict] = {}

    def register(self, name: str, **capabilities) -> Callable[[T], T]:
        def add(item: T) -> T:
            if name in self._items:
                raise ValueError(f"{self.kind} '{name}' is registered twice")
            self._items[name] = item
            self._capabilities[name] = dict(capabilities)
            return item

        return add

    def capabilities(self, name: str) -> dict:
        """What ``name`` declared at registration (a copy; {} where it declared nothing)."""
        self.get(name)
        return dict(self._capabilities[name])

    def unknown_message(self, name: str) -> str:
        choices = ", ".join(sorted(self._items))
        return f"unknown {self.kind} '{name}'{did_you_mean(name, self._items)} (choices: {choices})"

    def get(self, name: str) -> T:
        if name not in self._items:
            raise KeyError(self.unknown_message(name))
        return self._items[name]

    def names(self) -> list[str]:
        return sorted(self._items)

    def __contains__(self, name: object) -> bool:
        return name in self._items
