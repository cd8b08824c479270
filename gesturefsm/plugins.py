"""Every extensible kind's registry by its entry-point group, and what ``gesturefsm plugins``
reports of them: each name, the distribution it came from, and what failed to load."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from gesturefsm.registry import Registry


def _sources() -> Registry:
    from gesturefsm.hand.source import SOURCES

    return SOURCES


def _backends() -> Registry:
    from gesturefsm.robot.robotspec import ROBOTS

    return ROBOTS


def _observers() -> Registry:
    from gesturefsm.observers import OBSERVERS

    return OBSERVERS


def _recognizers() -> Registry:
    from gesturefsm.recognize.kinds import RECOGNIZERS

    return RECOGNIZERS


def _conditions() -> Registry:
    from gesturefsm.recognize.rules.conditions import CONDITIONS

    return CONDITIONS


def _arms() -> Registry:
    from gesturefsm.robot.armfile import shipped_arms

    return shipped_arms()


# entry-point group -> its registry (imported only when asked: the registries' own modules are light)
GROUPS: dict[str, Callable[[], Registry]] = {
    "gesturefsm.sources": _sources,
    "gesturefsm.backends": _backends,
    "gesturefsm.observers": _observers,
    "gesturefsm.recognizers": _recognizers,
    "gesturefsm.conditions": _conditions,
    "gesturefsm.arms": _arms,
}


@dataclass
class PluginRow:
    """One registered name: its group, where it came from, its reference and whether it loads."""

    group: str
    name: str
    origin: str
    ref: str | None
    error: str | None = None

    def as_dict(self) -> dict:
        """The row as JSON."""
        return {"group": self.group, "name": self.name, "from": self.origin, "ref": self.ref, "error": self.error}


def report(load: bool = True) -> tuple[list[PluginRow], list[str]]:
    """Every registry's names and the problems met filling them (names refused, plugins that fail
    to import); with ``load``, each entry is imported to say whether it loads."""
    from gesturefsm.errors import RegistryError

    rows, problems = [], []
    for group, registry_of in GROUPS.items():
        reg = registry_of()
        for name in reg.names():
            entry = reg.entry(name)
            error = None
            if load:
                try:
                    reg.get(name)
                except RegistryError as e:
                    error = str(e)
                except ModuleNotFoundError as e:  # an extra's module missing: said as the CLI says it
                    error = f"needs {e.name}"
            rows.append(PluginRow(group, name, entry.origin, entry.ref, error))
        problems += [p for p in reg.problems() if p not in problems]
    return rows, problems
