"""Named registries: YAML and the CLI refer to extensible things by name, and a plugin adds to
them by an entry point.

A registry with an entry-point ``group`` (``gesturefsm.sources``, ``gesturefsm.backends``, ...)
is filled, the first time it is asked, from that group's entry points: each is a name and a
lazy ``"module:attr"`` reference, imported only when that name is used, so listing the
backends imports neither pybullet nor zenoh. gesturefsm's own kinds are entry points of its
own ``pyproject.toml`` (read from the source tree when the package runs from one, so a clone's
edits need no reinstall), declared exactly as a plugin declares its own.

Two entries claiming one name: the first (gesturefsm's, then the other distributions' in name
order) keeps it and the later one is refused, with one line in :meth:`Registry.problems`. A
plugin that fails to import is one line there and a :class:`RegistryError` naming its
distribution when its name is used; every other name still works.
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Generic, TypeVar

from gesturefsm.errors import RegistryError

T = TypeVar("T")
OWN = "gesturefsm"  # the distribution whose entries come first


def did_you_mean(name: str, choices) -> str:
    """``"; did you mean 'x'?"`` for the closest of ``choices`` to ``name``, or ``""``: the one
    hint every "unknown ..." message of the package ends with."""
    close = difflib.get_close_matches(str(name), list(choices), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


@dataclass(frozen=True)
class Entry:
    """One registered name: where it comes from (a distribution, or ``code`` for one registered
    by a call) and its lazy ``module:attr`` reference (None once it is an object)."""

    name: str
    origin: str
    ref: str | None = None


@lru_cache(maxsize=1)
def _own_entry_points() -> dict[str, dict[str, str]] | None:
    """gesturefsm's own entry points by group, from the ``pyproject.toml`` beside the package when
    it runs from a source tree; None for an installed wheel (its metadata holds them)."""
    pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
    if not pyproject.is_file():
        return None
    import tomllib

    data = tomllib.loads(pyproject.read_text())
    if data.get("project", {}).get("name") != OWN:
        return None
    return {g: dict(v) for g, v in data["project"].get("entry-points", {}).items()}


def _entry_points(group: str) -> list[tuple[str, str, str]]:
    """(name, ``module:attr``, distribution) of every entry point of ``group``: gesturefsm's first,
    in its own order, then the other distributions' in name order."""
    from importlib import metadata

    own = _own_entry_points()
    rows = [(False, OWN, n, ref) for n, ref in (own or {}).get(group, {}).items()]
    for ep in metadata.entry_points(group=group):
        dist = ep.dist.name if ep.dist is not None else "?"
        if own is not None and dist == OWN:
            continue  # the source tree's pyproject.toml stands for the installed metadata
        rows.append((dist != OWN, dist, ep.name, ep.value))
    rows.sort(key=lambda r: (r[0], r[1]))  # stable: each distribution's entries keep their order
    return [(n, ref, dist) for _, dist, n, ref in rows]


class Registry(Generic[T]):
    """A mapping from names to objects of one kind, with "did you mean" on a miss; with an
    entry-point ``group``, filled lazily from it (see the module docstring)."""

    def __init__(self, kind: str, group: str | None = None, load: Callable[[object, Entry], T] | None = None):
        self.kind = kind
        self.group = group
        self._load = load  # what an entry's (or a registered) object becomes (default: itself)
        self._items: dict[str, T] = {}
        self._entries: dict[str, Entry] = {}
        self._problems: list[str] = []
        self._filled = group is None

    # -- filling ---------------------------------------------------------------------------------
    def _fill(self) -> None:
        if self._filled:
            return
        self._filled = True
        for name, ref, dist in _entry_points(self.group):
            if name in self._entries:
                first = self._entries[name].origin
                self._problems.append(
                    f"{self.kind} {name!r} from {dist} ({ref}) refused: {first} has that name already"
                )
                continue
            self._entries[name] = Entry(name, dist, ref)

    def register(self, name: str, item: T | None = None, origin: str = "code") -> Callable[[T], T] | T:
        """Register ``item`` under ``name`` from code (a test's own entry, a kind made at run
        time, gesturefsm's own data files as ``origin="gesturefsm"``); without ``item`` act as a
        decorator. Registered before the registry is first asked, it comes before every plugin."""
        if item is not None:
            self._add(name, item, origin)
            return item

        def decorate(obj: T) -> T:
            self._add(name, obj, origin)
            return obj

        return decorate

    def _add(self, name: str, item: T, origin: str) -> None:
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is registered twice (first by {self._entries[name].origin})")
        entry = Entry(name, origin)
        self._entries[name] = entry
        self._items[name] = self._load(item, entry) if self._load is not None else item

    def unregister(self, name: str) -> None:
        """Forget ``name`` (a plugin unloaded, a test's own entry)."""
        self._items.pop(name, None)
        self._entries.pop(name, None)

    def reload(self) -> None:
        """Read the entry points again (a plugin installed while this process runs): what code
        registered stays, every entry point's name is looked up afresh."""
        for name, entry in list(self._entries.items()):
            if entry.ref is not None:
                self.unregister(name)
        self._problems = []
        self._filled = self.group is None
        _own_entry_points.cache_clear()

    # -- asking ----------------------------------------------------------------------------------
    def get(self, name: str) -> T:
        """The item registered as ``name`` (its module imported now, the first time); else a
        :class:`RegistryError` with a suggestion, or naming the plugin that failed to load."""
        self._fill()
        if name in self._items:
            return self._items[name]
        entry = self._entries.get(name)
        if entry is None:
            raise RegistryError(self.unknown_message(name))
        try:
            item = self._resolve(entry)
        except Exception as e:
            if isinstance(e, ModuleNotFoundError) and entry.origin == OWN:
                raise  # an extra of gesturefsm's own not installed: the CLI names the extra to install
            line = f"{self.kind} {name!r} from {entry.origin} ({entry.ref}) failed to load: {type(e).__name__}: {e}"
            if line not in self._problems:
                self._problems.append(line)
            raise RegistryError(line) from None
        self._items[name] = item
        return item

    def _resolve(self, entry: Entry) -> T:
        module, _, attr = entry.ref.partition(":")
        obj = importlib.import_module(module)
        for part in attr.split(".") if attr else ():
            obj = getattr(obj, part)
        return self._load(obj, entry) if self._load is not None else obj

    def entry(self, name: str) -> Entry:
        """Where ``name`` comes from (its distribution and reference)."""
        self._fill()
        if name not in self._entries:
            raise RegistryError(self.unknown_message(name))
        return self._entries[name]

    def problems(self) -> list[str]:
        """What went wrong filling this registry so far: names refused, plugins that failed to load."""
        self._fill()
        return list(self._problems)

    def unknown_message(self, name: str) -> str:
        """The message for an unknown ``name``: the closest match and every known name."""
        self._fill()
        hint = did_you_mean(name, self._entries)
        known = ", ".join(sorted(self._entries))
        return f"unknown {self.kind} {name!r}{hint} (known: {known})"

    def __contains__(self, name: object) -> bool:
        self._fill()
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        self._fill()
        return iter(list(self._entries))

    def names(self) -> list[str]:
        """The registered names, in registration order (gesturefsm's, then the plugins')."""
        self._fill()
        return list(self._entries)
