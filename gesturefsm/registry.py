"""Named registries: YAML and the CLI refer to extensible things by name."""

from __future__ import annotations

import difflib
from typing import Generic, TypeVar
from collections.abc import Callable, Iterator

from gesturefsm.errors import RegistryError

T = TypeVar("T")


def did_you_mean(name: str, choices) -> str:
    """``"; did you mean 'x'?"`` for the closest of ``choices`` to ``name``, or ``""``: the one
    hint every "unknown ..." message of the package ends with."""
    close = difflib.get_close_matches(str(name), list(choices), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


class Registry(Generic[T]):
    """A mapping from names to objects of one kind, with "did you mean" on a miss."""

    def __init__(self, kind: str):
        self.kind = kind
        self._items: dict[str, T] = {}

    def register(self, name: str, item: T | None = None) -> Callable[[T], T] | T:
        """Register ``item`` under ``name``; without ``item`` act as a decorator."""
        if item is not None:
            self._add(name, item)
            return item

        def decorate(obj: T) -> T:
            self._add(name, obj)
            return obj

        return decorate

    def _add(self, name: str, item: T) -> None:
        if name in self._items:
            raise ValueError(f"{self.kind} {name!r} is registered twice")
        self._items[name] = item

    def unregister(self, name: str) -> None:
        """Forget ``name`` (a plugin unloaded, a test's own entry)."""
        self._items.pop(name, None)

    def get(self, name: str) -> T:
        """The item registered as ``name``; else a :class:`RegistryError` with a suggestion."""
        try:
            return self._items[name]
        except KeyError:
            raise RegistryError(self.unknown_message(name)) from None

    def unknown_message(self, name: str) -> str:
        """The message for an unknown ``name``: the closest match and every known name."""
        hint = did_you_mean(name, self._items)
        known = ", ".join(sorted(self._items))
        return f"unknown {self.kind} {name!r}{hint} (known: {known})"

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def names(self) -> list[str]:
        """The registered names, in registration order."""
        return list(self._items)
