"""Gesture files (``gestures/*.yaml``) parsed and checked into a :class:`GestureSet`.

A static gesture is a conjunction of hysteresis latches over named features
(thesis 6.3: gest_on = AND of its features, gest_off = OR of their negations);
``open``/``closed`` name fingers, ``touch``/``apart`` fingertip pairs, ``when``
any feature. Latches with the same feature and thresholds are shared. A dynamic
gesture names a detector ``kind`` (see :mod:`gesturefsm.recognize.rules.detectors`) and
its parameters. A value gesture maps a feature to 0..1 (eq. 6.1). The order of the
``static`` list is the priority when several gestures are on.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from gesturefsm import shipped
from gesturefsm.errors import ConfigError, content_errors
from gesturefsm.hand.features import FEATURE_INDEX, PAIR_NAMES
from gesturefsm.hand.frame import FINGERS
from gesturefsm.recognize.rules.detectors import DETECTORS
from gesturefsm.recognize.events import SPECIAL
from gesturefsm.yamlio import Doc, UniqueNames, load_yaml, strip_lines
from gesturefsm.registry import did_you_mean

SHIPPED = shipped.path("gestures/thesis.yaml")
VERSION = 1


@dataclass(frozen=True)
class Latch:
    """A hysteresis boolean over one feature.

    ``above``: turns on when value >= ``on``, off when value < ``off`` (on >= off).
    Otherwise: on when value <= ``on``, off when value > ``off`` (on <= off).
    """

    feature: str
    above: bool
    on: float
    off: float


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


def _feature(doc: Doc, name: str) -> str:
    if name not in FEATURE_INDEX:
        hint = did_you_mean(name, FEATURE_INDEX)
        raise doc.error(f"{doc.what}: unknown feature {name!r}{hint} (`gesturefsm features --names` lists them)")
    return name


def _pair(doc: Doc, text: str) -> str:
    a, _, b = text.partition("_")
    for cand in (f"{a}_{b}", f"{b}_{a}"):
        if cand in PAIR_NAMES:
            return cand
    raise doc.error(f"{doc.what}: unknown fingertip pair {text!r} (e.g. thumb_index, middle_ring)")


def _finger(doc: Doc, name: str) -> str:
    if name not in FINGERS:
        raise doc.error(f"{doc.what}: unknown finger {name!r} (fingers: {', '.join(FINGERS)})")
    return name


def _thresholds(doc: Doc, above: bool, on_key: str = "on", off_key: str = "off") -> tuple[float, float]:
    on = doc.number(on_key, required=True)
    off = doc.number(off_key, on)
    if above and on < off:
        raise doc.error(
            f"{doc.what}: on {on} is below off {off}; a rising condition needs on >= off "
            "(it turns on at 'on' and stays on until it falls under 'off')"
        )
    if not above and on > off:
        raise doc.error(
            f"{doc.what}: on {on} is above off {off}; a falling condition needs on <= off "
            "(it turns on under 'on' and stays on until it rises over 'off')"
        )
    return on, off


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
    finger_thr: dict[str, tuple[float, float]] = {}
    if lat.has("open"):
        od = lat.sub("open", "latches.open")
        od.check_keys(FINGERS)
        for f in FINGERS:
            finger_thr[f] = _thresholds(od.sub(f, f"latches.open.{f}"), above=True)
    touch_thr: dict[str, tuple[float, float]] = {}
    touch_default = None
    if lat.has("touch"):
        td = lat.sub("touch", "latches.touch")
        td.check_keys(["default", *PAIR_NAMES])
        if td.has("default"):
            touch_default = _thresholds(td.sub("default", "latches.touch.default"), above=False)
        for k in td.keys():
            if k != "default":
                touch_thr[k] = _thresholds(td.sub(k, f"latches.touch.{k}"), above=False)

    new_name = UniqueNames("gesture", SPECIAL).claim

    static = []
    for item in top.list("static"):
        g = Doc(item, file, "static gesture", top.line)
        name = new_name(g)
        g.check_keys(["name", "description", "open", "closed", "touch", "apart", "when", "hold"])
        lits = []
        for key, want in (("open", True), ("closed", False)):
            for f in g.strings(key):
                _finger(g, f)
                if f not in finger_thr:
                    raise g.error(f"{g.what}: '{key}: {f}' needs latches.open.{f} thresholds")
                on, off = finger_thr[f]
                lits.append((b.latch(Latch(f"oc.{f}", True, on, off)), want))
        for key, want in (("touch", True), ("apart", False)):
            for text in g.strings(key):
                pair = _pair(g, text)
                thr = touch_thr.get(pair, touch_default)
                if thr is None:
                    raise g.error(f"{g.what}: '{key}: {text}' needs latches.touch thresholds")
                lits.append((b.latch(Latch(f"distn.{pair}", False, *thr)), want))
        for cond in g.list("when"):
            c = Doc(cond, file, f"{g.what} condition", g.line)
            c.check_keys(["feature", "above", "below", "off"])
            feat = _feature(c, c.string("feature", required=True))
            if c.has("above") == c.has("below"):
                raise c.error(f"{c.what}: give exactly one of above / below")
            above = c.has("above")
            on, off = _thresholds(c, above, "above" if above else "below", "off")
            lits.append((b.latch(Latch(feat, above, on, off)), True))
        if not lits:
            raise g.error(f"{g.what}: no conditions (use open, closed, touch, apart or when)")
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
        feat = _feature(g, g.string("feature", required=True))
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
