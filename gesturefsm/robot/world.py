"""The task world: the objects on the table as the machine's guards and the criteria see them.

:class:`TaskWorld` says what the tool holds, where the boxes are, how far each drawer is open and
how often each button was pressed. A simulation simulates all of it (``physics``); a real arm's
world is what its perception topics report, and :meth:`TaskWorld.observes` says which objects'
states are measured live. :meth:`TaskWorld.contacts` returns None where nothing reports contacts.
Criteria that need what is not observed say they cannot be checked (:func:`cannot_check`),
rather than pass.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from gesturefsm.robot.scene import Scene


@dataclass
class Hold:
    """What the tool holds: an object, and for a drawer the socket it pulls."""

    name: str
    socket: tuple[str, int] | None = None


@dataclass
class ButtonState:
    """One button's clicks so far and whether its cap is down now."""

    clicks: int = 0
    down: bool = False

    def update(self, depth: float, travel: float) -> None:
        """A click is the cap pushed past 70 % of its travel; it counts again once back above 30 %."""
        if not self.down and depth > 0.7 * travel:
            self.down = True
            self.clicks += 1
        elif self.down and depth < 0.3 * travel:
            self.down = False


@runtime_checkable
class TaskWorld(Protocol):
    """What every task world offers (see :class:`gesturefsm.robot.sim.Simulation` and
    :class:`gesturefsm.robot.ros2.backend.Ros2World`)."""

    scene: Scene
    hold: Hold | None  # what the tool holds, None when nothing
    physics: bool  # True when contacts and object states are simulated, not measured

    def reset(self) -> None:
        """Nothing held, every click forgotten, the objects back where the scene has them (where
        they are simulated; a real world is where perception says)."""

    def attach(self) -> str | None:
        """The tool is on: hold the object in whose zone the tool is. Returns its name, or None."""

    def release(self) -> str | None:
        """The tool is off: what it held is let go. Returns its name, or None."""

    def contacts(self) -> list[tuple[str, str]] | None:
        """Robot links touching what they should not, since the last call; None: not observed."""

    def nearest_object(self) -> tuple[str | None, float, int | None]:
        """The object whose action point is nearest the tool tip: (name, distance, socket)."""

    def zone_of(self, name: str) -> float:
        """The action zone radius of an object (m)."""

    def box_position(self, name: str) -> np.ndarray:
        """Where a box is: measured when :meth:`observes` it, else the scene's position."""

    def socket_opening(self, drawer: str, k: int) -> float:
        """How far socket ``k`` of a drawer is open (m): measured, or the scene's 0."""

    def clicks(self, name: str) -> int:
        """How often a button was pressed since the reset (0 when not observed)."""

    def observes(self, name: str) -> bool:
        """True when this object's state is known live (simulated or measured)."""

    def contradicted(self, name: str) -> str | None:
        """Why this object's reported state (``contacts``: the contacts) is not believed (it
        contradicted itself), or None."""


def nearest_object(
    scene: Scene,
    tip: np.ndarray,
    box_position: Callable[[str], np.ndarray],
    socket_opening: Callable[[str, int], float],
) -> tuple[str | None, float, int | None]:
    """The object whose action point (a box's top, a socket's handle, a button's cap) is
    nearest ``tip``: (name, distance, socket index or None)."""
    best: tuple[str | None, float, int | None] = (None, float("inf"), None)
    for box in scene.boxes:
        d = float(np.linalg.norm(tip - (box_position(box.name) + np.array([0, 0, box.size[2] / 2]))))
        if d < best[1]:
            best = (box.name, d, None)
    for dr in scene.drawers:
        for k in range(dr.sockets):
            d = float(np.linalg.norm(tip - dr.handle_point(k, socket_opening(dr.name, k))))
            if d < best[1]:
                best = (dr.name, d, k)
    for b in scene.buttons:
        d = float(np.linalg.norm(tip - b.action_point))
        if d < best[1]:
            best = (b.name, d, None)
    return best


def object_in_zone(world: TaskWorld) -> tuple[str, object, int | None] | None:
    """The object in whose action zone the tool is: (name, the scene's object, socket index or
    None), or None when the tool is in no object's zone."""
    name, dist, k = world.nearest_object()
    if name is None or dist > world.zone_of(name):
        return None
    return name, world.scene.objects()[name], k


def cannot_check(world: TaskWorld, what: str) -> str:
    """The reason a criterion cannot be checked in ``world`` (for its outcome)."""
    kind = "no physics" if not world.physics else "not observed"
    return f"cannot be checked: {what} is not observed by this robot backend ({kind})"
