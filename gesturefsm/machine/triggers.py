"""Trigger names: how recognizer and robot events are spelled in behaviour YAML.

Syntax ``[left:|right:]gesture[.kind[:seconds]]``::

    grab.onset   grab.offset   point.hold:2   swipe_left (= swipe_left.onset)
    left:grab.onset   unknown   no_hand   robot.reached   robot.unreachable   estop

The right hand is the default side. Each spelling maps to one identifier the
machine uses (``right__grab__onset``), so diagrams stay readable and YAML stays short.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from gesturefsm.recognize.events import KINDS, NO_HAND, NONE, UNKNOWN, GestureEvent

ROBOT_EVENTS = ("reached", "unreachable", "blocked", "attached", "released", "clicked",
                "stale", "recovered")   # the last two: a real arm's joint state stopped, came back
SYSTEM = ("estop", "reset", "tick")
_RX = re.compile(r"^(?:(left|right):)?([A-Za-z_][A-Za-z0-9_]*)(?:\.(onset|offset|hold|[a-z]+)(?::([0-9.]+))?)?$")


@dataclass(frozen=True)
class Trigger:
    side: str | None      # None for robot and system events
    gesture: str          # gesture name, or robot / estop / reset
    kind: str             # onset, offset, hold, or a robot event
    hold_s: float = 0.0

    @property
    def name(self) -> str:
        if self.gesture == "robot":
            return f"robot__{self.kind}"
        if self.gesture in SYSTEM:
            return self.gesture
        hold = f"__{self.hold_s:g}s".replace(".", "_") if self.kind == "hold" else ""
        return f"{self.side}__{self.gesture}__{self.kind}{hold}"

    @property
    def text(self) -> str:
        if self.gesture == "robot":
            return f"robot.{self.kind}"
        if self.gesture in SYSTEM:
            return self.gesture
        side = "" if self.side == "right" else f"{self.side}:"
        hold = f":{self.hold_s:g}" if self.kind == "hold" else ""
        return f"{side}{self.gesture}.{self.kind}{hold}"


def parse_trigger(text: str) -> Trigger:
    """Parse a YAML trigger; ``ValueError`` with the reason when it does not parse."""
    m = _RX.match(text.strip()) if isinstance(text, str) else None
    if not m:
        raise ValueError(f"trigger {text!r} is not of the form [left:]gesture[.onset|.offset|.hold:SECONDS]")
    side, gesture, kind, arg = m.groups()
    if gesture == "robot":
        if side or kind not in ROBOT_EVENTS:
            raise ValueError(f"robot triggers are robot.<{'|'.join(ROBOT_EVENTS)}>, got {text!r}")
        return Trigger(None, "robot", kind)
    if gesture in SYSTEM:
        if side or kind:
            raise ValueError(f"{gesture!r} takes no side or kind")
        return Trigger(None, gesture, "")
    kind = kind or "onset"
    if kind not in KINDS:
        raise ValueError(f"trigger kind {kind!r} is not one of {', '.join(KINDS)}")
    if (kind == "hold") != (arg is not None):
        raise ValueError("a hold trigger needs its seconds (gesture.hold:2) and only hold takes them")
    return Trigger(side or "right", gesture, kind, float(arg) if arg else 0.0)


def event_triggers(e: GestureEvent) -> list[str]:
    """The machine triggers a recognizer event fires."""
    if e.kind == "hold":
        return [Trigger(e.side, e.gesture, "hold", e.held_s).name]
    return [Trigger(e.side, e.gesture, e.kind).name]


SPECIAL_GESTURES = (NONE, UNKNOWN, NO_HAND)


def offset_gestures(triggers) -> set[tuple[str, str]]:
    """The (side, gesture) pairs whose offsets a behaviour's trigger names react to."""
    out = set()
    for name in triggers:
        parts = name.split("__")
        if len(parts) == 3 and parts[2] == "offset":
            out.add((parts[0], parts[1]))
    return out


def sided(spec: str | None) -> set[tuple[str | None, str]]:
    """A settings gesture (``rock``, ``left:open_hand``) as (side or None for either, gesture) pairs."""
    if not spec:
        return set()
    side, _, name = spec.rpartition(":")
    return {(side or None, name)}
