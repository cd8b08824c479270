"""Trigger names: how recognizer and robot events are spelled in behaviour YAML.

Syntax ``[left:|right:]gesture[.kind[:seconds]]``::

    grab.onset   grab.offset   point.hold:2   swipe_left (= swipe_left.onset)
    left:grab.onset   unknown   no_hand   robot.reached   robot.unreachable   estop
    key.scrub_forward   (a command a person gives by key, e.g. on the dashboard)

The right hand is the default side. Each spelling maps to one identifier the
machine uses (``right__grab__onset``), so diagrams stay readable and YAML stays short.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from gesturefsm.recognize.events import KINDS, NO_HAND, NONE, UNKNOWN, GestureEvent

ROBOT_EVENTS = (
    "reached",
    "unreachable",
    "blocked",
    "attached",
    "released",
    "clicked",
    "stale",
    "recovered",
    "fault",
)  # the last three: a real arm's joint state stopped, came back, was refused as implausible
SYSTEM = ("estop", "reset", "tick")
_RX = re.compile(
    r"^(?:(left|right):)?([A-Za-z_][A-Za-z0-9_]*)(?:\.(onset|offset|hold|[a-z][a-z0-9_]*)(?::([0-9.]+))?)?$"
)


@dataclass(frozen=True)
class Trigger:
    """A machine trigger: the side (None for robot, key and system events), gesture, kind, and hold
    time (s) of hold triggers."""

    side: str | None  # None for robot, key and system events
    gesture: str  # gesture name, or robot / key / estop / reset
    kind: str  # onset, offset, hold, a robot event or a key command
    hold_s: float = 0.0

    @property
    def name(self) -> str:
        """The machine's trigger name (``right__open_hand__onset``, ``robot__attached``)."""
        if self.gesture in ("robot", "key"):
            return f"{self.gesture}__{self.kind}"
        if self.gesture in SYSTEM:
            return self.gesture
        hold = f"__{self.hold_s:g}s".replace(".", "_") if self.kind == "hold" else ""
        return f"{self.side}__{self.gesture}__{self.kind}{hold}"

    @property
    def text(self) -> str:
        """The trigger as behaviour YAML spells it (``open_hand.onset``, ``left:fist.hold:1``)."""
        if self.gesture in ("robot", "key"):
            return f"{self.gesture}.{self.kind}"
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
    if gesture == "key":
        if side or not kind or arg is not None:
            raise ValueError(f"key triggers are key.<command> (key.scrub_forward), got {text!r}")
        return Trigger(None, "key", kind)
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


def robot_trigger(event: str) -> str:
    """The machine trigger of one robot event (``attached`` -> ``robot__attached``)."""
    if event not in ROBOT_EVENTS:
        raise ValueError(f"no robot event {event!r} (known: {', '.join(ROBOT_EVENTS)})")
    return Trigger(None, "robot", event).name


def hand_gesture(text: str) -> Trigger:
    """A gesture on a side, as settings name one (``left:open_hand``, ``thumbs_up``): the
    trigger parser's spelling without a kind. ``ValueError`` otherwise."""
    t = parse_trigger(text)
    if t.side is None or "." in text:
        raise ValueError(f"{text!r} is not a gesture with an optional side (left:open_hand)")
    return t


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
