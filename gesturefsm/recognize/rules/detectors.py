"""Deterministic dynamic gestures (thesis 6.3.2): small per-frame detectors over velocities.

Each detector kind is registered under the name gesture YAML uses in ``kind:``
and declares its parameters with defaults (``PARAMS``), which the loader checks.
A detector sees one processed frame at a time (plus the selected static gesture
and the hand's ring buffer) and returns True on the frame the gesture completes.
"""

from __future__ import annotations

import math

import numpy as np

from gesturefsm.hand.buffer import RingBuffer
from gesturefsm.hand.features import FEATURE_INDEX, S_INDEX_V, S_PALM_V
from gesturefsm.hand.frame import AXIS_NAMES, DIRECTIONS
from gesturefsm.registry import Registry

DETECTORS: Registry = Registry("dynamic gesture kind")
# a detector's axis as (index, sign) in the sensor frame
AXES = {name: (int(np.flatnonzero(DIRECTIONS[d])[0]), float(sum(DIRECTIONS[d]))) for name, d in AXIS_NAMES.items()}


class Detector:
    """Base: parameters from YAML, plus the refractory period every detector has."""

    PARAMS: dict = {}
    CHOICES: dict = {}

    def __init__(self, refractory_s: float = 0.5, **params):
        self.p = {**self.PARAMS, **params}
        self.refractory_s = refractory_s
        self._last_fire = -math.inf
        self._pose_from = None
        self.reset()

    def reset(self) -> None:
        """Forget any gesture in progress (the base detector keeps none)."""
        pass

    def ready(self, t: float) -> bool:
        """True when the refractory period (s) since the last firing has passed at ``t``."""
        return t - self._last_fire >= self.refractory_s

    def pose_held(self, top: str, t: float) -> float:
        """How long the required ``pose`` has been the selected static gesture (0 if not)."""
        if top != self.p.get("pose"):
            self._pose_from = None
            return 0.0
        if self._pose_from is None:
            self._pose_from = t
        return t - self._pose_from

    def fired(self, t: float) -> bool:
        """Record a firing at ``t`` and reset; returns True (the value ``update`` returns)."""
        self._last_fire = t
        self.reset()
        return True

    def update(self, t: float, x: np.ndarray, top: str, buf: RingBuffer) -> bool:
        """Feed one frame at ``t`` (s): features ``x``, the selected static gesture ``top`` and
        the feature history; True when the gesture fires."""
        raise NotImplementedError


@DETECTORS.register("swipe")
class Swipe(Detector):
    """Main-axis palm speed above ``main_speed`` while the side axes stay below
    ``side_speed`` (eq. 6.27, absolute values), after the hand was still for ``still_s``.
    Fires when the stroke ends (main speed back under ``main_speed``) if the palm
    covered ``min_distance`` at speed: a short poke (touch) is no swipe."""

    PARAMS = {
        "axis": "x",
        "main_speed": 0.4,
        "side_speed": 0.1,
        "still_s": 0.2,
        "still_speed": 0.1,
        "max_gap_s": 0.3,
        "max_stroke_s": 1.0,
        "min_distance": 0.08,
    }
    CHOICES = {"axis": tuple(AXES)}

    def reset(self):
        """Forget the stroke and the still run before it."""
        self._axis, self._sign = AXES[self.p["axis"]]
        self._sides = [i for i in range(3) if i != self._axis]
        self._still_from = None  # start of the current still run
        self._still_run = 0.0  # length of the last completed still run
        self._still_end = -math.inf  # when it ended
        self._stroke_t = None
        self._side_max = 0.0

    def update(self, t, x, top, buf):
        """Feed one frame; True when a stroke along the axis, after a still run, is complete."""
        v = x[S_PALM_V]
        speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        p = self.p
        if self._stroke_t is None:
            if speed < p["still_speed"]:
                if self._still_from is None:
                    self._still_from = t
                self._still_run = t - self._still_from
                self._still_end = t
            else:
                self._still_from = None
            main = self._sign * v[self._axis]
            if main > p["main_speed"] and self._still_run >= p["still_s"] and t - self._still_end <= p["max_gap_s"]:
                self._stroke_t = self._prev_t = t
                self._dist = 0.0
                self._side_max = max(abs(v[i]) for i in self._sides)
            return False
        main = self._sign * v[self._axis]
        self._dist += max(main, 0.0) * (t - self._prev_t)
        self._prev_t = t
        self._side_max = max(self._side_max, *(abs(v[i]) for i in self._sides))
        if t - self._stroke_t > p["max_stroke_s"]:
            self.reset()
            return False
        if main < p["main_speed"]:
            ok = self._side_max < p["side_speed"] and self._dist >= p["min_distance"] and self.ready(t)
            self.reset()
            return self.fired(t) if ok else False
        return False


@DETECTORS.register("touch")
class Touch(Detector):
    """Point and push the hand along ``axis`` (palm speed > ``main_speed``, at least
    ``min_travel`` metres), then stop (speed < ``stop_speed``) within ``window_s`` while
    still pointing (eq. 6.28-6.30, on the palm velocity as the thesis)."""

    PARAMS = {
        "axis": "-z",
        "main_speed": 0.3,
        "stop_speed": 0.15,
        "window_s": 0.8,
        "dominance": 0.7,
        "min_travel": 0.02,
        "pose": "point",
        "pose_hold_s": 0.2,
    }
    CHOICES = {"axis": tuple(AXES)}

    def reset(self):
        """Forget the push in progress."""
        self._axis, self._sign = AXES[self.p["axis"]]
        self._push_t = None
        self._travel = 0.0
        self._prev_t = None

    def update(self, t, x, top, buf):
        """Feed one frame; True when a push along the axis with the pose held stops far enough on."""
        v = x[S_PALM_V]
        speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        p = self.p
        along = self._sign * v[self._axis]
        dt = 0.0 if self._prev_t is None else t - self._prev_t
        self._prev_t = t
        held = self.pose_held(top, t)
        if speed > p["main_speed"] and along > p["dominance"] * speed and held >= p["pose_hold_s"]:
            if self._push_t is None:
                self._travel = 0.0
            self._push_t = t
            self._travel += along * dt
            return False
        if self._push_t is not None:
            self._travel += max(along, 0.0) * dt
            if t - self._push_t > p["window_s"]:
                self._push_t = None
            elif speed < p["stop_speed"] and top == p["pose"] and self._travel >= p["min_travel"] and self.ready(t):
                return self.fired(t)
        return False


@DETECTORS.register("pin")
class Pin(Detector):
    """Palm still (< ``palm_still``) while the index tip moves along ``axis`` faster than
    ``tip_speed`` for at least ``min_travel`` metres (eq. 6.31-6.32); fires when the tip
    stops at the bottom of the tap. The travel keeps sensor jitter from tapping."""

    PARAMS = {
        "axis": "-y",
        "tip_speed": 0.25,
        "palm_still": 0.1,
        "dominance": 0.6,
        "min_travel": 0.015,
        "pose": "point",
        "pose_hold_s": 0.3,
        "max_tap_s": 0.5,
    }
    CHOICES = {"axis": tuple(AXES)}

    def reset(self):
        """Forget the tap in progress."""
        self._axis, self._sign = AXES[self.p["axis"]]
        self._tap_t = None
        self._travel = 0.0
        self._prev_t = None

    def update(self, t, x, top, buf):
        """Feed one frame; True when an index tap along the axis, palm still and pose held, ends."""
        p = self.p
        dt = 0.0 if self._prev_t is None else t - self._prev_t
        self._prev_t = t
        pv = x[S_PALM_V]
        palm = math.sqrt(pv[0] * pv[0] + pv[1] * pv[1] + pv[2] * pv[2])
        v = x[S_INDEX_V]
        speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        if palm >= p["palm_still"]:
            self._tap_t = None
            return False
        along = self._sign * v[self._axis]
        held = self.pose_held(top, t)
        if self._tap_t is None:
            if speed > p["tip_speed"] and along > p["dominance"] * speed and held >= p["pose_hold_s"]:
                self._tap_t = t
                self._travel = 0.0
            return False
        self._travel += max(along, 0.0) * dt
        if t - self._tap_t > p["max_tap_s"]:
            self._tap_t = None
        elif speed < 0.5 * p["tip_speed"]:
            # still pointing at the bottom: a finger curling into a fist is no tap
            ok = self._travel >= p["min_travel"] and top == p["pose"] and self.ready(t)
            self._tap_t = None
            return self.fired(t) if ok else False
        return False


@DETECTORS.register("circle")
class Circle(Detector):
    """The ``point`` (index tip or palm) turns ``min_turns`` of a circle in ``plane``
    within ``window_s`` (taking at least ``min_duration_s``), radius ``min_radius``..``max_radius``;
    ``direction`` cw or ccw as seen from the positive third axis (for the x-y plane: as
    the user sees it). With ``pose`` set, that static gesture must be held throughout:
    a hand changing pose sweeps its fingertips through loops too."""

    PARAMS = {
        "direction": "cw",
        "plane": "xy",
        "point": "index",
        "min_turns": 0.85,
        "min_radius": 0.02,
        "max_radius": 0.2,
        "roundness": 0.4,
        "window_s": 1.6,
        "min_speed": 0.1,
        "min_duration_s": 0.4,
        "pose": "",
    }
    CHOICES = {"direction": ("cw", "ccw"), "plane": ("xy", "xz", "yz"), "point": ("index", "palm")}

    def reset(self):
        """Take the plane, point and direction from the parameters; ignore history before now."""
        a, b = self.p["plane"]
        prefix = "tip.index" if self.p["point"] == "index" else "palm"
        self._cols = [FEATURE_INDEX[f"{prefix}.{a}"], FEATURE_INDEX[f"{prefix}.{b}"]]
        self._speed_col = FEATURE_INDEX["index_speed" if self.p["point"] == "index" else "palm_speed"]
        self._sign = -1.0 if self.p["direction"] == "cw" else 1.0
        self._since = -math.inf  # ignore history from before the last fire

    def fired(self, t):
        """Record a firing at ``t``; later updates ignore the history before it. Returns True."""
        super().fired(t)
        self._since = t
        return True

    def update(self, t, x, top, buf):
        """Feed one frame; True when the trailing run of motion is a round enough circle in the
        plane, in the given direction."""
        p = self.p
        if p["pose"] and self.pose_held(top, t) == 0.0 and top != p["pose"]:
            return False
        v = x[S_INDEX_V] if p["point"] == "index" else x[S_PALM_V]
        if math.sqrt(float(v @ v)) < p["min_speed"] or not self.ready(t):
            return False
        ts, rows = buf.window(p["window_s"])
        speed = rows[:, self._speed_col]
        slow = np.flatnonzero((speed < 0.5 * p["min_speed"]) | (ts <= self._since))
        start = slow[-1] + 1 if len(slow) else 0  # only the trailing run of motion
        if len(ts) - start < 20 or ts[-1] - ts[start] < p["min_duration_s"]:
            return False
        if p["pose"] and self._pose_from > ts[start]:
            return False
        xy = rows[start:, self._cols]
        # centre by an algebraic circle fit (Kasa): an arc's centroid is not its centre,
        # and angles around the centroid would count a 90-degree arc as half a turn
        A = np.column_stack((xy, np.ones(len(xy))))
        sol, *_ = np.linalg.lstsq(A, -(xy * xy).sum(1), rcond=None)
        c = -0.5 * sol[:2]
        d = xy - c
        r = np.sqrt((d * d).sum(1))
        rm = r.mean()
        if not (p["min_radius"] <= rm <= p["max_radius"]) or r.std() > p["roundness"] * rm:
            return False
        ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        turn = self._sign * (ang[-1] - ang[0]) / (2 * np.pi)
        if turn >= p["min_turns"]:
            return self.fired(t)
        return False
