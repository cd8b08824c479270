"""Dynamic-gesture trajectories: a window of hand frames -> a fixed-length multichannel series.

Thesis 6.4.2: cut the gesture window, resample it with cubic interpolation to a
fixed length (default 100), move positions to a reference point (eq. 6.37) and
scale them (eq. 6.38), differences for velocities. What the thesis leaves open is
which signals to use; a *channel* is one named signal, and a :class:`TrajectorySpec`
says which channels with what weight (the weight multiplies the channel, so it is
its share of every distance, DTW or Euclidean). Shape channels are divided by the
hand's size so that a small and a large hand give the same series.

Measured on ../shared/data/guinevere (bench/dynamic_methods.py): eq. 6.38's min-max
scaling per axis blows a nearly still hand's tremor up to the size of a swipe
(44.6% for DTW 1-NN on the palm path against 81.5% with positions in metres), so the
default scales positions by a fixed length (``scale: fixed``) and keeps min-max as
an option.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from collections.abc import Callable, Sequence

import numpy as np
from scipy.interpolate import CubicSpline

from gesturefsm.errors import ConfigError, DataError
from gesturefsm.hand.frame import Hand
from gesturefsm.registry import Registry

REFERENCES = ("mean", "first", "middle")
SCALES = ("fixed", "minmax", "extent")


@dataclass
class Track:
    """The raw signals of one hand over a window, sensor frame, metres, seconds."""

    t: np.ndarray  # (T,)
    palm: np.ndarray  # (T, 3)
    tips: np.ndarray  # (T, 5, 3) fingertips
    normal: np.ndarray  # (T, 3)
    direction: np.ndarray  # (T, 3)
    hand_size: float  # median middle-finger length (mcp -> tip), m
    joints: np.ndarray | None = None  # (T, 5, 5, 3) every joint, for landmark models (recognize/landmarks.py)
    wrist: np.ndarray | None = None  # (T, 3), NaN where the tracker has none

    @classmethod
    def from_hands(cls, t: Sequence[float], hands: Sequence[Hand]) -> "Track":
        """A track from hand frames at times ``t`` (s); fewer than 4 frames: :class:`DataError`."""
        if len(hands) < 4:
            raise DataError(f"a trajectory needs at least 4 frames with a hand, got {len(hands)}")
        joints = np.array([h.joints for h in hands])
        size = float(np.median(np.linalg.norm(joints[:, 2, 4] - joints[:, 2, 1], axis=1)))
        return cls(
            np.asarray(t, float),
            np.array([h.palm_position for h in hands]),
            joints[:, :, 4],
            np.array([h.palm_normal for h in hands]),
            np.array([h.palm_direction for h in hands]),
            max(size, 1e-3),
            joints,
            np.array([h.wrist for h in hands]),
        )

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        """The track's length in time (s)."""
        return float(self.t[-1] - self.t[0])


@dataclass
class ChannelContext:
    """What a channel function sees: the track, the reference point, the scale kind and its metres."""

    track: Track
    reference: str
    scale: str
    scale_m: float

    def position(self, p: np.ndarray) -> np.ndarray:
        """Eq. 6.37 (minus a reference point) then the scale: fixed metres, eq. 6.38, or the path's extent."""
        ref = {"mean": p.mean(0), "first": p[0], "middle": p[len(p) // 2]}[self.reference]
        q = p - ref
        if self.scale == "minmax":
            lo, hi = p.min(0), p.max(0)
            return (p - lo) / np.maximum(hi - lo, 1e-6)
        if self.scale == "extent":
            return q / max(float(np.ptp(p, axis=0).max()), 1e-6)
        return q / self.scale_m


CHANNELS: Registry[tuple[int, Callable[[ChannelContext], np.ndarray]]] = Registry("trajectory channel")


def _channel(name: str, width: int):
    def deco(fn):
        CHANNELS.register(name, (width, fn))
        return fn

    return deco


@_channel("palm", 3)
def _palm(c: ChannelContext) -> np.ndarray:
    return c.position(c.track.palm)


@_channel("index_tip", 3)
def _index_tip(c: ChannelContext) -> np.ndarray:
    return c.position(c.track.tips[:, 1])


@_channel("palm_velocity", 3)
def _palm_velocity(c: ChannelContext) -> np.ndarray:
    """Palm velocity by differences (thesis), in units of 0.5 m/s: keeps the speed a resampled path loses."""
    tr = c.track
    dt = np.gradient(tr.t)
    return np.gradient(tr.palm, axis=0) / np.maximum(dt, 1e-4)[:, None] / 0.5


@_channel("curl", 5)
def _curl(c: ChannelContext) -> np.ndarray:
    """Fingertip-to-palm distance per finger, in hand sizes (small = curled)."""
    tr = c.track
    return np.linalg.norm(tr.tips - tr.palm[:, None], axis=2) / tr.hand_size


@_channel("pinch", 1)
def _pinch(c: ChannelContext) -> np.ndarray:
    tr = c.track
    return np.linalg.norm(tr.tips[:, 0] - tr.tips[:, 1], axis=1, keepdims=True) / tr.hand_size


@_channel("tips", 15)
def _tips(c: ChannelContext) -> np.ndarray:
    """Fingertip offsets from the palm in sensor axes, in hand sizes: shape and orientation at once."""
    tr = c.track
    return ((tr.tips - tr.palm[:, None]) / tr.hand_size).reshape(len(tr), -1)


@_channel("normal", 3)
def _normal(c: ChannelContext) -> np.ndarray:
    return c.track.normal


@_channel("direction", 3)
def _direction(c: ChannelContext) -> np.ndarray:
    return c.track.direction


# Chosen on users 01-03 of guinevere by coordinate search (bench/dynamic_methods.py
# reports it also with the weights searched inside each fold, so without the test user).
DEFAULT_CHANNELS = {"palm": 2.0, "curl": 2.0, "pinch": 1.0, "normal": 1.0, "direction": 1.0, "tips": 0.5}


@dataclass
class TrajectorySpec:
    """How a window becomes a series: length, channels and weights, reference point and scale."""

    length: int = 100
    channels: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_CHANNELS))
    reference: str = "mean"
    scale: str = "fixed"
    scale_m: float = 0.1
    # weight of the series' rate of change, appended to it: derivative DTW (Keogh and Pazzani
    # 2001) mixed with the plain series (Gorecki and Luczak 2013); 0 leaves it out
    derivative: float = 0.0

    def __post_init__(self) -> None:
        if self.length < 4:
            raise ConfigError(f"trajectory length must be at least 4, got {self.length}", "length")
        if self.reference not in REFERENCES:
            raise ConfigError(f"reference must be one of {', '.join(REFERENCES)}, got {self.reference!r}", "reference")
        if self.scale not in SCALES:
            raise ConfigError(f"scale must be one of {', '.join(SCALES)}, got {self.scale!r}", "scale")
        if not self.channels:
            raise ConfigError("a trajectory needs at least one channel", "channels")
        if not np.isfinite(self.derivative) or self.derivative < 0:
            raise ConfigError(f"derivative weight must be a number >= 0, got {self.derivative!r}", "derivative")
        for name, w in self.channels.items():
            if name not in CHANNELS:
                raise ConfigError(CHANNELS.unknown_message(name), "channels")
            if not np.isfinite(w) or w < 0:
                raise ConfigError(f"channel {name}: weight must be a number >= 0, got {w!r}", "channels")

    @property
    def width(self) -> int:
        """The number of values a series frame has (D): the channels' widths summed, twice with a derivative."""
        base = sum(CHANNELS.get(n)[0] for n in self.channels)
        return 2 * base if self.derivative > 0 else base

    def as_dict(self) -> dict:
        """The spec as a JSON-ready dict (for a model card)."""
        return {
            "length": self.length,
            "channels": dict(self.channels),
            "reference": self.reference,
            "scale": self.scale,
            "scale_m": self.scale_m,
            "derivative": self.derivative,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "TrajectorySpec":
        """The spec a :meth:`as_dict` dict describes."""
        return cls(
            int(d["length"]),
            {k: float(v) for k, v in d["channels"].items()},
            d["reference"],
            d["scale"],
            float(d["scale_m"]),
            float(d.get("derivative", 0.0)),  # cards written before it existed had none
        )

    def series(self, track: Track) -> np.ndarray:
        """The weighted, resampled series ``(length, width)`` of one window."""
        ctx = ChannelContext(track, self.reference, self.scale, self.scale_m)
        cols = [CHANNELS.get(n)[1](ctx) * w for n, w in self.channels.items()]
        series = resample(track.t, np.hstack(cols), self.length)
        if self.derivative > 0:
            # per unit of the gesture's duration, so that a channel's derivative is on its own scale
            series = np.hstack([series, np.gradient(series, axis=0) * (self.length - 1) * self.derivative])
        return series


def resample(t: np.ndarray, x: np.ndarray, length: int) -> np.ndarray:
    """Cubic interpolation of ``x`` (T, D) at ``length`` evenly spaced instants over ``t``'s span."""
    t = np.asarray(t, float)
    keep = np.concatenate([[True], np.diff(t) > 0])  # a spline needs strictly increasing time
    t, x = t[keep], x[keep]
    if len(t) < 2:
        raise DataError("a trajectory needs at least two distinct timestamps")
    u = np.linspace(t[0], t[-1], length)
    if len(t) < 4:
        return np.stack([np.interp(u, t, x[:, j]) for j in range(x.shape[1])], 1)
    return CubicSpline(t, x, axis=0)(u)
