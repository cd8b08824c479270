"""Observers of a run: what sees every tick and writes something of it (a Rerun recording, a
video of the scene, a picture of its end, the ticks as JSON lines).

An :class:`ObserverSpec` says which observer and where it writes, as a pipeline spec, the CLI's
flags and code each say it; :data:`OBSERVERS` holds, by the name a spec uses, how to check and
open each observer: an entry point of ``gesturefsm.observers``, gesturefsm's own or a plugin's. :func:`open_observer` is the one place a spec
becomes an observer: :func:`gesturefsm.pipeline.build` calls it for the spec's observers, and
the pipeline finishes them when it closes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

from gesturefsm.errors import ConfigError
from gesturefsm.registry import Registry


@dataclass
class ObserverSpec:
    """Which observer, the file it writes and its options (``fps``, ``width``/``height``,
    ``name``...: each observer says which it reads). ``flag`` is where it was asked for, named in
    the messages about it (default ``--NAME``)."""

    name: str
    file: str | None = None
    options: dict = field(default_factory=dict)
    flag: str | None = None

    @property
    def where(self) -> str:
        """What a message about this observer names: its flag."""
        return self.flag or f"--{self.name}"


@dataclass
class ObservedRun:
    """What an observer is told of the run it observes: what the run is (a title), its engine
    (None: the hand stage alone, as replay and recognize run it), the gestures recognized, whether
    the hands come from a camera (whose pictures there are to show), and the simulated operator."""

    what: str
    engine: object | None = None
    gestures: list[str] = field(default_factory=list)
    camera: bool = False
    operator: object | None = None


@runtime_checkable
class Observer(Protocol):
    """What every observer provides: it sees each tick, and is finished once the run is over."""

    def __call__(self, tick) -> None: ...

    def finish(self) -> str | None:
        """The run is over (the robot still stands): write what was kept; the line to tell the
        user what was written (None: nothing was)."""


@dataclass
class ObserverKind:
    """How one observer is checked before a run (a bad output costs no run) and opened for one;
    ``writes_file``: its spec must name the file it writes."""

    open: Callable[[ObserverSpec, ObservedRun], Observer]
    check: Callable[[ObserverSpec], None] = lambda spec: None
    writes_file: bool = True


# the entry points of ``gesturefsm.observers`` (gesturefsm's own are in its pyproject.toml)
OBSERVERS: Registry[ObserverKind] = Registry("observer", "gesturefsm.observers")


def observer_kind(name: str) -> ObserverKind:
    """The observer registered as ``name``; else a :class:`~gesturefsm.errors.RegistryError`
    naming the closest observer and every known one."""
    return OBSERVERS.get(name)


def check_observer(spec: ObserverSpec) -> None:
    """Refuse, before any work, an observer that cannot write what ``spec`` asks for."""
    kind = observer_kind(spec.name)
    if kind.writes_file and not spec.file:
        raise ConfigError(f"the {spec.name} observer writes a file: name it", spec.where)
    kind.check(spec)


def open_observer(spec: ObserverSpec, run: ObservedRun) -> Observer:
    """The observer ``spec`` asks for, opened for ``run`` by its registered kind."""
    return observer_kind(spec.name).open(spec, run)


def finish_observers(observers) -> list[str]:
    """Finish each of ``observers`` in order; the lines to tell the user what they wrote."""
    said, failed = [], None
    for observer in observers:
        try:  # one observer's trouble leaves the others' files whole
            said.append(observer.finish())
        except Exception as e:
            failed = failed or e
    if failed is not None:
        raise failed
    return [line for line in said if line]
