"""The native recording format (spec: docs/recording-format.md), version 1.

One ``.npz`` file (numpy's zip of arrays, read with ``allow_pickle=False``) per
recording: frame arrays, hand arrays indexed by frame, and a JSON header. Values
are float64 in SI units, so a save/load round trip is exact.
"""

from __future__ import annotations

import json
import time
import zipfile
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from gesturefsm.errors import DataError
from gesturefsm.hand.frame import Frame, Hand, SIDES
from gesturefsm.hand.source import SOURCES, SourceBase

FORMAT = "gesturefsm-recording"
VERSION = 1
EXT = ".npz"
_VEC_FIELDS = ("palm_position", "palm_normal", "palm_direction", "palm_velocity", "wrist", "elbow")
_SHAPES = {"frame_t": (-1,), "frame_id": (-1,), "frame_label": (-1,), "frame_independent": (-1,),
           "hand_frame": (-1,), "hand_id": (-1,), "hand_side": (-1,), "hand_confidence": (-1,),
           "joints": (-1, 5, 5, 3), **{f: (-1, 3) for f in _VEC_FIELDS}}


def save_recording(path: str | Path, frames: Iterable[Frame], **meta) -> Path:
    """Write ``frames`` to ``path``; ``meta`` (user, label, rate_hz, source, ...) goes in the header."""
    frames = list(frames)
    labels = sorted({f.label for f in frames if f.label is not None})
    lab_index = {name: i for i, name in enumerate(labels)}
    hands = [(i, h) for i, f in enumerate(frames) for h in f.hands]
    arrays = {
        "frame_t": np.array([f.timestamp for f in frames], dtype=float),
        "frame_id": np.array([f.id for f in frames], dtype=np.int64),
        "frame_label": np.array([lab_index.get(f.label, -1) for f in frames], dtype=np.int32),
        "frame_independent": np.array([f.independent for f in frames], dtype=bool),
        "hand_frame": np.array([i for i, _ in hands], dtype=np.int64),
        "hand_id": np.array([h.id for _, h in hands], dtype=np.int64),
        "hand_side": np.array([SIDES.index(h.side) for _, h in hands], dtype=np.int8),
        "hand_confidence": np.array([h.confidence for _, h in hands], dtype=float),
        "joints": np.array([h.joints for _, h in hands], dtype=float).reshape(-1, 5, 5, 3),
    }
    for name in _VEC_FIELDS:
        arrays[name] = np.array([getattr(h, name) for _, h in hands], dtype=float).reshape(-1, 3)
    header = {"format": FORMAT, "version": VERSION, "units": {"length": "m", "time": "s"},
              "axes": "leap (x right, y up, z towards the user)", "labels": labels,
              "frames": len(frames), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"), **meta}
    arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as fh:
        np.savez_compressed(fh, **arrays)
    return path


def load_recording(path: str | Path) -> tuple[list[Frame], dict]:
    """Frames and header of a native recording; :class:`DataError` names file and field."""
    path = Path(path)
    where = str(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise DataError("no such file", where) from None
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as e:
        raise DataError(f"not a gesturefsm recording (truncated or not an .npz): {e}", where) from None
    if "header" not in data:
        raise DataError("not a gesturefsm recording: no header", where)
    try:
        header = json.loads(data["header"].tobytes().decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DataError(f"header is not valid JSON: {e}", where) from None
    if header.get("format") != FORMAT:
        raise DataError(f"header.format is {header.get('format')!r}, expected {FORMAT!r}", where)
    if header.get("version") != VERSION:
        raise DataError(f"header.version {header.get('version')!r} is not supported (this is version {VERSION})", where)
    for name, shape in _SHAPES.items():
        if name not in data:
            raise DataError(f"field {name} is missing", where)
        arr = data[name]
        if arr.ndim != len(shape) or any(s != -1 and s != a for s, a in zip(shape, arr.shape)):
            raise DataError(f"field {name} has shape {arr.shape}, expected {shape}", where)
    n, m = len(data["frame_t"]), len(data["hand_frame"])
    for name in ("frame_id", "frame_label", "frame_independent"):
        if len(data[name]) != n:
            raise DataError(f"field {name} has {len(data[name])} rows, frame_t has {n}", where)
    for name in ("hand_id", "hand_side", "hand_confidence", "joints", *_VEC_FIELDS):
        if len(data[name]) != m:
            raise DataError(f"field {name} has {len(data[name])} rows, hand_frame has {m}", where)
    if m and (data["hand_frame"].min() < 0 or data["hand_frame"].max() >= n):
        raise DataError("field hand_frame points outside the frames", where)
    if m and not np.isin(data["hand_side"], (0, 1)).all():
        raise DataError("field hand_side must be 0 (left) or 1 (right)", where)
    labels = header.get("labels", [])
    lab = data["frame_label"]
    if len(lab) and (lab.max() >= len(labels) or lab.min() < -1):
        raise DataError("field frame_label points outside header.labels", where)

    per_frame: list[list[Hand]] = [[] for _ in range(n)]
    vec = {name: data[name] for name in _VEC_FIELDS}
    for k in range(m):
        per_frame[int(data["hand_frame"][k])].append(Hand(
            int(data["hand_id"][k]), SIDES[int(data["hand_side"][k])], float(data["hand_confidence"][k]),
            vec["palm_position"][k], vec["palm_normal"][k], vec["palm_direction"][k], data["joints"][k],
            vec["palm_velocity"][k], vec["wrist"][k], vec["elbow"][k]))
    frames = [Frame(float(data["frame_t"][i]), tuple(per_frame[i]), int(data["frame_id"][i]),
                    bool(data["frame_independent"][i]), labels[lab[i]] if lab[i] >= 0 else None)
              for i in range(n)]
    return frames, header


def load_any(path: str | Path) -> tuple[list[Frame], dict]:
    """A native (.npz), leapjs (.json) or SHREC'17 skeleton (.txt) recording, chosen by extension."""
    from gesturefsm.hand.leapjs import load_leapjs

    path = Path(path)
    if path.suffix == EXT:
        return load_recording(path)
    if path.suffix == ".json":
        return load_leapjs(path)
    if path.suffix == ".txt":
        from gesturefsm.hand.shrec import load_shrec

        return load_shrec(path)
    raise DataError(f"unknown recording type {path.suffix!r} (expected {EXT}, .json or SHREC'17 .txt)",
                    str(path))


@SOURCES.register("replay")
class ReplaySource(SourceBase):
    """Replays a recording (native or leapjs) as fast as possible, or at recorded timing."""

    def __init__(self, path: str | Path, realtime: bool = False):
        self.path = Path(path)
        self.frames, self.header = load_any(self.path)
        self.rate_hz = float(self.header.get("rate_hz", 100.0))
        self.realtime = realtime

    def __iter__(self) -> Iterator[Frame]:
        if not self.realtime:
            yield from self.frames
            return
        start_wall = time.perf_counter()
        t0 = None
        for i, f in enumerate(self.frames):
            t = i / self.rate_hz if f.independent else f.timestamp
            if t0 is None:
                t0 = t
            wait = (t - t0) - (time.perf_counter() - start_wall)
            if wait > 0:
                time.sleep(wait)
            yield f


class FrameClock:
    """A recording's frames by time: ``clock(t)`` returns those recorded within ``t``
    seconds of the first, each once. For loops that step on their own clock."""

    def __init__(self, frames: list[Frame]):
        self._frames = frames
        self._i = 0
        self._t0 = next((f.timestamp for f in frames if not f.independent), 0.0)

    def __call__(self, t: float) -> list[Frame]:
        start = self._i
        while self._i < len(self._frames) and (
                self._frames[self._i].independent or self._frames[self._i].timestamp - self._t0 <= t):
            self._i += 1
        return self._frames[start:self._i]

    @property
    def done(self) -> bool:
        return self._i >= len(self._frames)
