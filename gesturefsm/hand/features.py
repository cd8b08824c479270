"""The processed frame: the thesis's features (ch. 5.2) as one named vector.

Every feature has a stable string name that gesture YAML refers to, e.g.
``oc.index`` (open/close of the index finger, 0 closed .. 1 open),
``distn.thumb_index`` (thumb-index tip distance over hand size) or
``palm_v.x`` (palm velocity, m/s). :data:`FEATURE_NAMES` lists them all, in order.

Conventions (see :mod:`gesturefsm.hand.frame` for axes and joints):
- direction vectors run from a bone's base to its tip; a zero-length or missing
  bone (the thumb's metacarpal; every carp joint in mmhgr) takes the palm direction;
- pitch = arcsin(-d_y), yaw = atan2(d_x, d_z) (thesis eq. 5.7-5.8, errata);
- ``ed.*`` are angle differences "previous link minus this bone" (eq. 5.13, the
  previous link of a metacarpal is the palm direction), wrapped to (-pi, pi];
- ``oc.<finger>`` = cos(theta / 2), theta the angle between the finger's base
  bone and its distal bone. This is the thesis's quaternion product q(e1).q(e4)
  (eq. 6.2) for a finger that flexes in a plane, without its Euler singularities.
  The base bone is the metacarpal (the palm direction where the carp is missing).
  The thumb has no useful base bone (zero-length metacarpal in the Leap model, and
  on real data its bone chain barely bends in a fist), so its theta is measured
  against the direction an open thumb points: half forward, one part sideways
  towards the thumb side of the palm. Measured on shared/data/mmhgr this separates
  ``five`` from ``fist_moved`` far better than the thumb's own bone angles
  (README, "Features on real data");
- hand size = |palm - middle mcp| + the middle finger's three phalanges (m).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from itertools import combinations

import numpy as np

from gesturefsm.hand.frame import BONES, FINGERS, Frame, Hand

_NAN3 = np.full(3, np.nan)
PAIRS = tuple(combinations(range(5), 2))
PAIR_NAMES = tuple(f"{FINGERS[a]}_{FINGERS[b]}" for a, b in PAIRS)
_PA = np.array([a for a, _ in PAIRS])
_PB = np.array([b for _, b in PAIRS])


def _names() -> list[str]:
    xyz = ("x", "y", "z")
    n = ["visible", "confidence"]
    n += [f"palm.{a}" for a in xyz] + [f"palm_v.{a}" for a in xyz] + ["palm_speed"]
    n += [f"normal.{a}" for a in xyz] + [f"direction.{a}" for a in xyz]
    n += ["hand.pitch", "hand.yaw", "hand.roll", "hand_size"]
    n += [f"tip.{f}.{a}" for f in FINGERS for a in xyz]
    n += [f"index_v.{a}" for a in xyz] + ["index_speed"]
    n += [f"dir.wrist.{a}" for a in xyz]
    n += [f"dir.{f}.{b}.{a}" for f in FINGERS for b in BONES for a in xyz]
    n += [f"pitch.{f}.{b}" for f in FINGERS for b in BONES]
    n += [f"yaw.{f}.{b}" for f in FINGERS for b in BONES]
    n += ["ed.wrist.pitch", "ed.wrist.yaw"]
    n += [f"ed.{f}.{b}.{k}" for f in FINGERS for b in BONES for k in ("pitch", "yaw")]
    n += [f"dist.{p}" for p in PAIR_NAMES] + [f"distn.{p}" for p in PAIR_NAMES]
    n += [f"oc.{f}" for f in FINGERS]
    return n


FEATURE_NAMES: tuple[str, ...] = tuple(_names())
FEATURE_INDEX: dict[str, int] = {name: i for i, name in enumerate(FEATURE_NAMES)}
N_FEATURES = len(FEATURE_NAMES)


def _slice(first: str, count: int) -> slice:
    i = FEATURE_INDEX[first]
    return slice(i, i + count)


S_PALM = _slice("palm.x", 3)
S_PALM_V = _slice("palm_v.x", 3)
S_NORMAL = _slice("normal.x", 3)
S_DIRECTION = _slice("direction.x", 3)
S_HAND_ANGLES = _slice("hand.pitch", 3)
S_TIPS = _slice("tip.thumb.x", 15)
S_INDEX_V = _slice("index_v.x", 3)
S_DIR_WRIST = _slice("dir.wrist.x", 3)
S_DIRS = _slice("dir.thumb.metacarpal.x", 60)
S_PITCH = _slice("pitch.thumb.metacarpal", 20)
S_YAW = _slice("yaw.thumb.metacarpal", 20)
S_ED_WRIST = _slice("ed.wrist.pitch", 2)
S_ED = _slice("ed.thumb.metacarpal.pitch", 40)
S_DIST = _slice("dist.thumb_index", 10)
S_DISTN = _slice("distn.thumb_index", 10)
S_OC = _slice("oc.thumb", 5)
I_VISIBLE = FEATURE_INDEX["visible"]
I_CONF = FEATURE_INDEX["confidence"]
I_PALM_SPEED = FEATURE_INDEX["palm_speed"]
I_HAND_SIZE = FEATURE_INDEX["hand_size"]
I_INDEX_SPEED = FEATURE_INDEX["index_speed"]


def _wrap1(a: float) -> float:
    return math.pi - (math.pi - a) % (2 * math.pi)


def wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


def pitch_yaw(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tait-Bryan pitch and yaw of unit vectors ``(..., 3)`` in Leap axes."""
    return np.arcsin(np.minimum(np.maximum(-d[..., 1], -1.0), 1.0)), np.arctan2(d[..., 0], d[..., 2])


def bone_directions(hand: Hand) -> np.ndarray:
    """Unit bone directions ``(5, 4, 3)``; missing or zero-length bones take the palm direction."""
    v = hand.joints[:, 1:] - hand.joints[:, :-1]
    length = np.sqrt(np.einsum("fbk,fbk->fb", v, v))
    ok = length > 1e-6  # False for NaN too
    with np.errstate(invalid="ignore", divide="ignore"):
        d = v / length[..., None]
    if not ok.all():
        d[~ok] = hand.palm_direction
    return d


def hand_size(hand: Hand) -> float:
    """Palm to middle mcp plus the middle finger's phalanges, metres."""
    m = hand.joints[2]
    seg = np.vstack((m[1] - hand.palm_position, m[2:] - m[1:4]))
    return float(np.sqrt(np.einsum("ik,ik->i", seg, seg)).sum())


@dataclass(slots=True)
class ProcessedFrame:
    """The features of one hand at one instant (thesis table 5.2), by name."""

    t: float
    side: str
    hand_id: int
    values: np.ndarray
    hand: Hand | None = None

    def __getitem__(self, name: str) -> float:
        return float(self.values[FEATURE_INDEX[name]])

    def as_dict(self) -> dict[str, float]:
        """The feature vector as feature name -> value."""
        return dict(zip(FEATURE_NAMES, self.values.tolist()))


def compute_features(hand: Hand, palm_v: np.ndarray, index_v: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Fill the feature vector of one hand; velocities come from the caller's state."""
    x = np.empty(N_FEATURES) if out is None else out
    x[I_VISIBLE] = 1.0
    x[I_CONF] = hand.confidence
    x[S_PALM] = hand.palm_position
    x[S_PALM_V] = palm_v
    x[I_PALM_SPEED] = np.sqrt(palm_v @ palm_v)
    x[S_NORMAL] = hand.palm_normal
    x[S_DIRECTION] = hand.palm_direction
    dx, dy, dz = hand.palm_direction.tolist()
    n = hand.palm_normal
    nx, ny, nz = n.tolist()
    hp, hy = math.asin(min(1.0, max(-1.0, -dy))), math.atan2(dx, dz)
    x[S_HAND_ANGLES] = (hp, hy, math.atan2(nx, -ny))
    tips = hand.joints[:, 4]
    x[S_TIPS] = tips.ravel()
    x[S_INDEX_V] = index_v
    x[I_INDEX_SPEED] = np.sqrt(index_v @ index_v)

    w = hand.palm_position - hand.wrist
    wn = math.sqrt(w @ w)
    if wn > 1e-6:  # False for a missing (NaN) wrist too
        dw = w / wn
        wp, wy = math.asin(min(1.0, max(-1.0, -dw[1]))), math.atan2(dw[0], dw[2])
    else:
        dw = _NAN3
        wp = wy = math.nan
    x[S_DIR_WRIST] = dw
    d = bone_directions(hand)
    x[S_DIRS] = d.ravel()
    pitch, yaw = pitch_yaw(d)
    x[S_PITCH] = pitch.ravel()
    x[S_YAW] = yaw.ravel()
    x[S_ED_WRIST] = (_wrap1(wp - hp), _wrap1(wy - hy))
    ed = np.empty((5, 4, 2))
    ed[:, 0, 0] = hp - pitch[:, 0]
    ed[:, 0, 1] = hy - yaw[:, 0]
    ed[:, 1:, 0] = pitch[:, :3] - pitch[:, 1:]
    ed[:, 1:, 1] = yaw[:, :3] - yaw[:, 1:]
    x[S_ED] = wrap(ed).ravel()

    diff = tips[_PA] - tips[_PB]
    dist = np.sqrt(np.einsum("pk,pk->p", diff, diff))
    size = hand_size(hand)
    x[I_HAND_SIZE] = size
    x[S_DIST] = dist
    # a degenerate hand (the sanitizer drops those; a caller may not use it) gives NaN, never a ZeroDivisionError
    x[S_DISTN] = dist / size if size > 1e-9 else np.nan

    base = d[:, 0].copy()
    sgn = -1.0 if hand.side == "left" else 1.0  # lateral = direction x normal, towards the thumb
    ref = (
        0.5 * dx + sgn * (dy * nz - dz * ny),
        0.5 * dy + sgn * (dz * nx - dx * nz),
        0.5 * dz + sgn * (dx * ny - dy * nx),
    )
    rn = math.sqrt(ref[0] ** 2 + ref[1] ** 2 + ref[2] ** 2)
    base[0] = (ref[0] / rn, ref[1] / rn, ref[2] / rn) if rn > 1e-12 else (math.nan,) * 3
    cos = np.einsum("fk,fk->f", base, d[:, 3])
    x[S_OC] = np.sqrt(np.minimum(np.maximum(0.5 * (1.0 + cos), 0.0), 1.0))
    return x


class _HandState:
    __slots__ = ("hand_id", "t", "palm", "tip", "index_v", "palm_v")

    def __init__(self, hand_id, t, palm, tip, index_v, palm_v):
        self.hand_id, self.t, self.palm, self.tip = hand_id, t, palm, tip
        self.index_v, self.palm_v = index_v, palm_v


class FeatureExtractor:
    """Frames in, one :class:`ProcessedFrame` per side out (thesis: left and right kept, others discarded).

    Per side it keeps the most confident hand at or above ``min_confidence``
    (default 0: recognizers, not this stage, decide that a poorly tracked hand is
    ``unknown``), differentiates the index tip (and the palm, when the sensor
    gives no palm velocity) against that hand's previous frame, and starts over
    when the hand id changes (counted in ``hand_changes``): velocities never
    mix two hands. The first frame of a hand has zero finite-difference velocity.
    Finite-difference velocities are low-passed with time constant
    ``velocity_tau_s`` (sensor jitter differentiated at 100 Hz is otherwise tenths of m/s).
    """

    def __init__(self, min_confidence: float = 0.0, filter_factory=None, velocity_tau_s: float = 0.02):
        self.min_confidence = min_confidence
        self.velocity_tau_s = velocity_tau_s
        self.filter_factory = filter_factory
        self._state: dict[str, _HandState] = {}
        self._filters: dict[str, object] = {}
        self.hand_changes = 0
        self.low_confidence = 0

    def select(self, frame: Frame) -> dict[str, Hand]:
        """The most confident hand of each side, ignoring (and counting) hands below
        ``min_confidence``."""
        best: dict[str, Hand] = {}
        for h in frame.hands:
            if h.confidence < self.min_confidence:
                self.low_confidence += 1
                continue
            cur = best.get(h.side)
            if cur is None or h.confidence > cur.confidence:
                best[h.side] = h
        return best

    def process(self, frame: Frame) -> dict[str, ProcessedFrame]:
        """The processed frame of each side's selected hand; a side whose hand is gone starts fresh."""
        out = {}
        chosen = self.select(frame)
        for side in tuple(self._state):
            if side not in chosen:
                del self._state[side]  # hand lost: a returning hand starts fresh
                self._filters.pop(side, None)
        for side, hand in chosen.items():
            out[side] = self._one(frame, side, hand)
        return out

    def _one(self, frame: Frame, side: str, hand: Hand) -> ProcessedFrame:
        t = frame.timestamp
        st = self._state.get(side)
        if st is not None and st.hand_id != hand.id:
            self.hand_changes += 1
            st = None
            self._filters.pop(side, None)
        if self.filter_factory is not None and not frame.independent:
            filt = self._filters.get(side)
            if filt is None:
                filt = self._filters[side] = self.filter_factory()
            hand = filt(hand, t)
        tip = hand.joints[1, 4]
        palm_v = hand.palm_velocity
        sensor_palm_v = bool(np.isfinite(palm_v).all())
        if st is None or frame.independent or t <= st.t:
            index_v = np.zeros(3)
            if not sensor_palm_v:
                palm_v = np.zeros(3)
        else:
            dt = t - st.t
            a = dt / (self.velocity_tau_s + dt)
            index_v = st.index_v + a * ((tip - st.tip) / dt - st.index_v)
            if not sensor_palm_v:
                palm_v = st.palm_v + a * ((hand.palm_position - st.palm) / dt - st.palm_v)
        if not frame.independent:
            self._state[side] = _HandState(hand.id, t, hand.palm_position, tip, index_v, palm_v)
        values = compute_features(hand, palm_v, index_v)
        return ProcessedFrame(t, side, hand.id, values, hand)
