"""Gesture files (``gestures/*.yaml``) parsed and checked into a :class:`GestureSet`.

A static gesture is a conjunction of hysteresis latches over named features
(thesis 6.3: gest_on = AND of its features, gest_off = OR of their negations), each
from a condition kind of :mod:`gesturefsm.recognize.rules.conditions` (``open``/``closed``
name fingers, ``touch``/``apart`` fingertip pairs, ``when`` any feature). Latches with
the same feature and thresholds are shared. A dynamic
gesture names a detector ``kind`` (see :mod:`gesturefsm.recognize.rules.detectors`) and
its parameters. A value gesture maps a feature to 0..1 (eq. 6.1). The order of the
``static`` list is the priority when several gestures are on.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from gesturefsm import shipped
from gesturefsm.errors import ConfigError, content_errors
from gesturefsm.hand.features import PAIR_NAMES
from gesturefsm.hand.frame import FINGERS
from gesturefsm.recognize.events import SPECIAL
from gesturefsm.recognize.rules.conditions import (
    Latch,
    LatchDefaults,
    condition_kinds,
    feature,
    kinds_in_words,
    thresholds,
)
from gesturefsm.recognize.rules.detectors import DETECTORS
from gesturefsm.yamlio import Doc, UniqueNames, load_yaml, strip_lines

SHIPPED = shipped.path("gestures/thesis.yaml")
VERSION = 1


@dataclass(frozen=True)
class StaticGesture:
    """A static gesture: its name, the latch states it needs, how long they must hold (s), its line."""

    name: str
    literals: tuple[tuple[int, bool], ...]  # (latch index, wanted state)
    hold_s: float
    line: int | None


@dataclass(frozen=True)
class DynamicGesture:
    """A dynamic gesture: its name, detector kind and parameters, refractory period (s), its line."""

    name: str
    kind: str
    params: dict
    refractory_s: float
    line: int | None


@dataclass(frozen=True)
class ValueGesture:
    """A value gesture: a feature normalised between ``lo`` and ``hi`` (adapted when ``adapt``), its line."""

    name: str
    feature: str
    lo: float
    hi: float
    adapt: bool
    line: int | None


@dataclass
class GestureSet:
    """A parsed gesture file: its path, minimum confidence, hold event marks (s), latches, the static,
    dynamic and value gestures, and the raw data."""

    path: str
    min_confidence: float
    hold_marks: tuple[float, ...]
    latches: list[Latch]
    static: list[StaticGesture]
    dynamic: list[DynamicGesture]
    values: list[ValueGesture]
    raw: dict = field(repr=False, default_factory=dict)

    @property
    def names(self) -> list[str]:
        """Every gesture's name: static, then dynamic, then value."""
        return [g.name for g in self.static] + [g.name for g in self.dynamic] + [g.name for g in self.values]


class _Builder:
    def __init__(self, file: str):
        self.file = file
        self.latches: list[Latch] = []
        self._index: dict[Latch, int] = {}

    def latch(self, latch: Latch) -> int:
        if latch not in self._index:
            self._index[latch] = len(self.latches)
            self.latches.append(latch)
        return self._index[latch]


@content_errors(file_arg=1)
def parse_gestures(data, file: str) -> GestureSet:
    """Build a :class:`GestureSet` from loaded YAML (with line markers)."""
    top = Doc(data, file, "gesture file", 1)
    top.check_keys(
        ["version", "description", "min_confidence", "hold_events", "latches", "static", "dynamic", "values"]
    )
    top.check_version(VERSION)
    min_conf = top.number("min_confidence", 0.3, min=0.0, max=1.0)
    marks = top.list("hold_events") or [0.5, 1.0, 2.0]
    if not all(isinstance(m, (int, float)) and not isinstance(m, bool) and m > 0 for m in marks):
        raise top.error("hold_events must be a list of positive seconds")
    b = _Builder(file)

    # default thresholds of the finger and touch latches
    lat = top.sub("latches") if top.has("latches") else Doc({}, file, "latches", 1)
    lat.check_keys(["open", "touch"])
    defaults = LatchDefaults()
    if lat.has("open"):
        od = lat.sub("open", "latches.open")
        od.check_keys(FINGERS)
        for f in FINGERS:
            defaults.fingers[f] = thresholds(od.sub(f, f"latches.open.{f}"), above=True)
    if lat.has("touch"):
        td = lat.sub("touch", "latches.touch")
        td.check_keys(["default", *PAIR_NAMES])
        if td.has("default"):
            defaults.pair_default = thresholds(td.sub("default", "latches.touch.default"), above=False)
        for k in td.keys():
            if k != "default":
                defaults.pairs[k] = thresholds(td.sub(k, f"latches.touch.{k}"), above=False)

    new_name = UniqueNames("gesture", SPECIAL).claim

    static = []
    for item in top.list("static"):
        g = Doc(item, file, "static gesture", top.line)
        name = new_name(g)
        kinds = condition_kinds()
        g.check_keys(["name", "description", *kinds.names(), "hold"])
        lits = [
            (b.latch(latch), want)
            for kind in kinds.names()
            if g.has(kind)
            for latch, want in kinds.get(kind)(g, kind, defaults)
        ]
        if not lits:
            raise g.error(f"{g.what}: no conditions (use {kinds_in_words()})")
        static.append(StaticGesture(name, tuple(lits), g.number("hold", 0.0, min=0.0), g.line))

    dynamic = []
    for item in top.list("dynamic"):
        g = Doc(item, file, "dynamic gesture", top.line)
        name = new_name(g)
        kind = g.string("kind", required=True)
        if kind not in DETECTORS:
            raise g.error(f"{g.what}: {DETECTORS.unknown_message(kind)}")
        det = DETECTORS.get(kind)
        g.check_keys(["name", "description", "kind", "refractory", *det.PARAMS])
        params = {}
        for key, default in det.PARAMS.items():
            if key in det.CHOICES:
                params[key] = g.string(key, default, choices=det.CHOICES[key])
            elif isinstance(default, str):
                params[key] = g.string(key, default)
            else:
                params[key] = g.number(key, default, min=0.0)
        dynamic.append(DynamicGesture(name, kind, params, g.number("refractory", 0.5, min=0.0), g.line))

    values = []
    for item in top.list("values"):
        g = Doc(item, file, "value gesture", top.line)
        name = new_name(g)
        g.check_keys(["name", "description", "feature", "min", "max", "adapt"])
        feat = feature(g, g.string("feature", required=True))
        lo, hi = g.number("min", 0.0), g.number("max", required=True)
        if hi <= lo:
            raise g.error(f"{g.what}: max {hi} must be above min {lo}")
        values.append(ValueGesture(name, feat, lo, hi, g.boolean("adapt", True), g.line))

    # static gestures referenced by detectors (touch and pin need "point") must exist
    static_names = {g.name for g in static}
    for d in dynamic:
        pose = d.params.get("pose")
        if pose and pose not in static_names:  # "" means any pose
            raise ConfigError(f"gesture {d.name!r}: pose {pose!r} is not a static gesture of this file", file, d.line)
    return GestureSet(
        file, min_conf, tuple(float(m) for m in marks), b.latches, static, dynamic, values, strip_lines(data)
    )


@content_errors()
def load_gestures(path: str | Path | None = None) -> GestureSet:
    """A gesture file (the shipped thesis set when ``path`` is None)."""
    path = shipped.resolve(path) if path else SHIPPED
    return parse_gestures(load_yaml(path), str(path))
