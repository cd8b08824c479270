"""Read leapjs JSON: the Leap SDK's JSON frames (as in shared/data/guinevere, mmhgr).

Files are ``{"frames": n, "data": [frame, ...]}`` (optionally ``"static": true`` for
independent samples without timestamps) or a bare list of frames. Values are in mm
and µs; we convert to m and s. Real files have several hands, spurious left hands,
frames with no hand, no wrist and no carp joint: those parse to NaN fields, and
:class:`~gesturefsm.hand.source.FrameSanitizer` decides what to drop and counts it.
"""

from __future__ import annotations

import math
from pathlib import Path
from collections.abc import Iterator

import numpy as np

from gesturefsm import jsonio
from gesturefsm.errors import ConfigError, DataError, content_errors
from gesturefsm.hand.frame import Frame, Hand
from gesturefsm.hand.source import SourceBase, SourceSpec

MM = 1e-3
MAX_FRAMES = 2_000_000  # 5.5 hours at 100 Hz; the JSON size limit usually comes first
_JOINT_KEYS = ("carpPosition", "mcpPosition", "pipPosition", "dipPosition", "tipPosition")
_NAN3 = np.full(3, np.nan)


def _vec(d: dict, key: str, scale: float = 1.0) -> np.ndarray:
    v = d.get(key)
    if isinstance(v, (list, tuple)) and len(v) == 3:
        try:
            return np.asarray(v, dtype=float) * scale
        except (TypeError, ValueError):
            return _NAN3.copy()
    return _NAN3.copy()


def _float(d: dict, key: str, default: float = np.nan) -> float:
    v = d.get(key, default)
    try:
        return float(v)
    except (TypeError, ValueError):
        return np.nan


def _int(v, default: int) -> int:
    """An id: a finite number (1e999 reads as inf, and int(inf) raises OverflowError), else ``default``."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        return default
    return int(v)


def parse_frame(raw: dict, index: int, independent: bool) -> Frame:
    """One leapjs frame dict -> :class:`Frame` (SI units). Never raises on content."""
    if not isinstance(raw, dict):
        return Frame(np.nan, (), index, independent)
    pointables = raw.get("pointables") or []
    by_hand: dict = {}
    for p in pointables:
        if isinstance(p, dict):
            by_hand.setdefault(p.get("handId"), []).append(p)
    hands = []
    for h in raw.get("hands") or []:
        if not isinstance(h, dict):
            continue
        joints = np.full((5, 5, 3), np.nan)
        for p in by_hand.get(h.get("id"), []):
            f = p.get("type")
            if isinstance(f, int) and 0 <= f < 5:
                for j, key in enumerate(_JOINT_KEYS):
                    joints[f, j] = _vec(p, key, MM)
        side = h.get("type")
        hands.append(
            Hand(
                id=_int(h.get("id"), -1),
                side=side if isinstance(side, str) else "?",
                confidence=_float(h, "confidence", 1.0),
                palm_position=_vec(h, "palmPosition", MM),
                palm_normal=_vec(h, "palmNormal"),
                palm_direction=_vec(h, "direction"),
                joints=joints,
                palm_velocity=_vec(h, "palmVelocity", MM),
                wrist=_vec(h, "wrist", MM),
                elbow=_vec(h, "elbow", MM),
            )
        )
    if independent:
        t = index * 0.01
    else:
        t = _float(raw, "timestamp") * 1e-6
    return Frame(t, tuple(hands), _int(raw.get("id", index), index), independent)


@content_errors(DataError, 0)
def load_leapjs(path: str | Path) -> tuple[list[Frame], dict]:
    """All frames of a leapjs file and its header fields (``rate_hz``, ``static``).

    Raises :class:`DataError` naming the file (and line for broken JSON).
    """
    path = Path(path)
    doc = jsonio.read_json(path, DataError)  # size, depth, number length and NaN limits
    if isinstance(doc, list):
        raw_frames, static = doc, False
    elif isinstance(doc, dict) and isinstance(doc.get("data"), list):
        raw_frames, static = doc["data"], doc.get("static", False)
        if not isinstance(static, bool):  # bool("false") is True: every frame would be independent
            raise DataError(f'"static" must be true or false, got {static!r:.40}', str(path))
    else:
        raise DataError('not a leapjs recording: expected a list of frames or {"data": [frame, ...]}', str(path), 1)
    if len(raw_frames) > MAX_FRAMES:
        raise DataError(f"{len(raw_frames)} frames is over the limit of {MAX_FRAMES}", str(path))
    frames = []
    for i, f in enumerate(raw_frames):
        try:
            frames.append(parse_frame(f, i, static))
        except (TypeError, ValueError, OverflowError, KeyError, AttributeError) as e:  # content we did not foresee
            raise DataError(f"frame {i}: cannot read it ({type(e).__name__})", str(path)) from None
    rates = [f.get("currentFrameRate") for f in raw_frames[:50] if isinstance(f, dict)]
    rates = [r for r in rates if isinstance(r, (int, float)) and not isinstance(r, bool) and 0 < r <= 10_000]
    rate = float(np.median(rates)) if rates else 100.0
    return frames, {"rate_hz": rate, "static": static, "format": "leapjs"}


class LeapJsSource(SourceBase):
    """Frames of one leapjs JSON file, as fast as they are read."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.frames, header = load_leapjs(self.path)
        self.rate_hz = header["rate_hz"]
        self.static = header["static"]

    def __iter__(self) -> Iterator[Frame]:
        return iter(self.frames)


def open_leapjs(spec: SourceSpec) -> LeapJsSource:
    """The leapjs JSON recording ``spec.file``, every frame as read."""
    if not spec.file:
        raise ConfigError("--source leapjs needs --file RECORDING.json", "--file")
    return LeapJsSource(spec.file)
