"""The native recording format (spec: docs/recording-format.md), version 1.

One ``.npz`` file (numpy's zip of arrays, read with ``allow_pickle=False``) per
recording: frame arrays, hand arrays indexed by frame, and a JSON header. Values
are float64 in SI units, so a save/load round trip is exact.

Writing is crash-safe (:class:`RecordingWriter`): frames go to ``<name>.npz.part``
as they arrive, in checksummed chunks flushed to disk (every 100 frames or second);
a complete recording becomes ``<name>.npz`` by an atomic rename. After a crash the
``.part`` keeps every complete chunk: :func:`recover` turns it into a recording.
An existing recording is never replaced unless ``overwrite`` is asked for.
"""

from __future__ import annotations

import io
import json
import os
import struct
import time
import zipfile
import zlib
from pathlib import Path
from collections.abc import Iterable, Iterator

import numpy as np

from gesturefsm.errors import DataError, content_errors
from gesturefsm.hand.frame import Frame, Hand, SIDES
from gesturefsm.hand.source import SOURCES, SourceBase

FORMAT = "gesturefsm-recording"
VERSION = 1
EXT = ".npz"
PART = ".part"  # a recording being written: <name>.npz.part (a journal of chunks)
JOURNAL = "gesturefsm-recording-journal"
_RECORD = struct.Struct("<8sQI")  # magic, payload bytes, CRC-32 of the payload
_MAGIC = b"GFSMCHNK"
_VEC_FIELDS = ("palm_position", "palm_normal", "palm_direction", "palm_velocity", "wrist", "elbow")
MAX_FRAMES = 2_000_000  # 5.5 hours at 100 Hz (a 20 M-frame file took 5 GB)
MAX_MEMBER_BYTES = 1 << 30  # one array, uncompressed, as the zip declares it
MAX_TOTAL_BYTES = 2 << 30  # all arrays together
MAX_HEADER_BYTES = 1 << 20
# array kinds (numpy dtype.kind) each field may have: "frame_independent" as strings marked every frame independent
_KINDS = {
    "frame_t": "fiu",
    "frame_id": "iu",
    "frame_label": "iu",
    "frame_independent": "b",
    "hand_frame": "iu",
    "hand_id": "iu",
    "hand_side": "iu",
    "hand_confidence": "fiu",
    "joints": "fiu",
    "header": "u",
}
_SHAPES = {
    "frame_t": (-1,),
    "frame_id": (-1,),
    "frame_label": (-1,),
    "frame_independent": (-1,),
    "hand_frame": (-1,),
    "hand_id": (-1,),
    "hand_side": (-1,),
    "hand_confidence": (-1,),
    "joints": (-1, 5, 5, 3),
    **{f: (-1, 3) for f in _VEC_FIELDS},
}


def _arrays(frames: list[Frame]) -> tuple[dict[str, np.ndarray], list[str]]:
    """The format's arrays for ``frames`` and the labels ``frame_label`` indexes."""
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
    return arrays, labels


def part_path(path: str | Path) -> Path:
    """Where the recording ``path`` is written until it is complete."""
    path = Path(path)
    return path.with_name(path.name + PART)


class RecordingWriter:
    """Writes a recording as its frames arrive, so a crash loses at most the last chunk.

    ``add`` buffers frames; every ``chunk_frames`` frames (or ``chunk_s`` seconds of them)
    the buffer is appended to ``<name>.npz.part`` as one record (magic, length, CRC-32,
    an .npz of the chunk's arrays) and flushed to disk with fsync. ``close`` turns the
    journal into ``<name>.npz`` (written to a temporary name, then renamed) and removes
    it. Use it as a context manager: an exception leaves the ``.part`` to :func:`recover`.
    """

    def __init__(
        self, path: str | Path, *, overwrite: bool = False, chunk_frames: int = 100, chunk_s: float = 1.0, **meta
    ):
        self.path = Path(path)
        self.part = part_path(self.path)
        self.overwrite = overwrite
        if not overwrite:
            if self.path.exists():
                raise DataError("already exists (pass --overwrite to replace it)", str(self.path))
            if self.part.exists():
                raise DataError(
                    "a half-written recording is in the way: keep what it holds with "
                    f"gesturefsm record --recover {self.path.parent}, or pass --overwrite",
                    str(self.part),
                )
        self.chunk_frames, self.chunk_s = chunk_frames, chunk_s
        self.meta = meta
        self.frames_written = 0
        self._buffer: list[Frame] = []
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.part, "wb")
        self._record(json.dumps({"format": JOURNAL, "version": VERSION, "meta": meta}).encode())

    def _record(self, payload: bytes) -> None:
        self._fh.write(_RECORD.pack(_MAGIC, len(payload), zlib.crc32(payload)) + payload)
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def add(self, frame: Frame) -> None:
        """One frame; written to disk with its chunk."""
        self._buffer.append(frame)
        b = self._buffer
        if len(b) >= self.chunk_frames or (
            not frame.independent and not b[0].independent and frame.timestamp - b[0].timestamp >= self.chunk_s
        ):
            self.flush()

    def extend(self, frames: Iterable[Frame]) -> None:
        """Add each of ``frames``."""
        for f in frames:
            self.add(f)

    def flush(self) -> None:
        """Write the buffered frames as one chunk now."""
        if not self._buffer:
            return
        arrays, labels = _arrays(self._buffer)
        arrays["header"] = np.frombuffer(json.dumps({"labels": labels}).encode(), dtype=np.uint8)
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        self._record(buf.getvalue())
        self.frames_written += len(self._buffer)
        self._buffer = []

    def close(self) -> Path:
        """Finish: the complete recording at ``path`` (the journal removed)."""
        self.flush()
        self._fh.close()
        out, _ = finish(self.part, self.path, self.overwrite)
        return out

    def abort(self) -> None:
        """Drop the recording: the journal is deleted, nothing is written."""
        self._fh.close()
        self.part.unlink(missing_ok=True)

    def __enter__(self) -> "RecordingWriter":
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.close()
        else:
            self._fh.close()  # the .part keeps every chunk written: recover() makes a recording of it


def _read_journal(part: Path) -> tuple[dict, list[dict], int]:
    """(meta, complete chunks' arrays, bytes after the last complete chunk) of a journal."""
    where = str(part)
    try:
        data = part.read_bytes()
    except OSError as e:
        raise DataError(f"cannot read: {e.strerror}", where) from None
    records, pos = [], 0
    while pos + _RECORD.size <= len(data):
        magic, n, crc = _RECORD.unpack_from(data, pos)
        payload = data[pos + _RECORD.size : pos + _RECORD.size + n]
        if magic != _MAGIC or len(payload) != n or zlib.crc32(payload) != crc:
            break  # a chunk cut short by the crash (or damaged): it and what follows are lost
        records.append(payload)
        pos += _RECORD.size + n
    if not records:
        raise DataError("not a recording journal, or cut before its first record", where)
    from gesturefsm import jsonio

    head = jsonio.loads(records[0], where)
    if not isinstance(head, dict) or head.get("format") != JOURNAL or not isinstance(head.get("meta"), dict):
        raise DataError(f"not a {JOURNAL}", where)
    chunks = []
    for payload in records[1:]:
        arrays = _read_npz(payload, where)
        arrays["labels"] = _header(arrays, where).get("labels", [])
        chunks.append(arrays)
    return head["meta"], chunks, len(data) - pos


def finish(part: str | Path, path: str | Path, overwrite: bool = False, **extra) -> tuple[Path, dict]:
    """Turn the journal ``part`` into the recording ``path`` (every complete chunk) and remove
    it; returns the path and what was kept (``frames``, ``chunks``, ``lost_bytes``)."""
    part, path = Path(part), Path(path)
    meta, chunks, lost = _read_journal(part)
    labels = sorted({name for c in chunks for name in c["labels"]})
    index = {name: i for i, name in enumerate(labels)}
    merged: dict[str, list] = {name: [] for name in _SHAPES}
    n_frames = 0
    for c in chunks:
        remap = np.array([index[name] for name in c["labels"]] + [-1], dtype=np.int32)
        for name in _SHAPES:
            a = c[name]
            if name == "hand_frame":
                a = a + n_frames
            elif name == "frame_label":
                a = remap[a]  # -1 indexes the appended -1
            merged[name].append(a)
        n_frames += len(c["frame_t"])
    empty, _ = _arrays([])
    arrays = {name: np.concatenate(v) if v else empty[name] for name, v in merged.items()}
    header = {
        "format": FORMAT,
        "version": VERSION,
        "units": {"length": "m", "time": "s"},
        "axes": "leap (x right, y up, z towards the user)",
        "labels": labels,
        "frames": n_frames,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        **meta,
        **extra,
    }
    arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez_compressed(fh, **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    if overwrite:
        os.replace(tmp, path)
    else:
        try:
            os.link(tmp, path)  # fails if path appeared meanwhile: never replace a recording unasked
        except FileExistsError:
            tmp.unlink()
            raise DataError("already exists (pass --overwrite to replace it)", str(path)) from None
        tmp.unlink()
    part.unlink()
    return path, {"frames": n_frames, "chunks": len(chunks), "lost_bytes": lost}


def recover(folder: str | Path, overwrite: bool = False) -> list[dict]:
    """Every ``*.npz.part`` under ``folder`` made into its recording (every complete chunk kept;
    header ``recovered: true``). One entry per journal: ``part``, ``path``, ``frames``,
    ``chunks``, ``lost_bytes`` or ``error``."""
    out = []
    for part in sorted(Path(folder).rglob(f"*{EXT}{PART}")):
        final = part.with_name(part.name[: -len(PART)])
        try:
            path, kept = finish(part, final, overwrite, recovered=True)
            out.append({"part": str(part), "path": str(path), **kept})
        except DataError as e:
            out.append({"part": str(part), "error": str(e)})
    return out


def save_recording(path: str | Path, frames: Iterable[Frame], overwrite: bool = False, **meta) -> Path:
    """Write ``frames`` to ``path`` through a :class:`RecordingWriter` (frames are on disk as they
    come); ``meta`` (user, label, rate_hz, source, ...) goes in the header."""
    with RecordingWriter(path, overwrite=overwrite, **meta) as w:
        w.extend(frames)
    return Path(path)


def _read_npz(source, where: str) -> dict[str, np.ndarray]:
    """The arrays of an .npz (a path or bytes), checked before anything is decompressed: each
    member's declared size, their total, each array header's shape against that size (numpy
    would allocate a declared shape before reading a byte), no object arrays, no pickle."""
    try:
        with zipfile.ZipFile(source if not isinstance(source, bytes) else io.BytesIO(source)) as zf:
            infos = zf.infolist()
            total = sum(i.file_size for i in infos)
            big = max(infos, key=lambda i: i.file_size, default=None)
            if big is not None and big.file_size > MAX_MEMBER_BYTES:
                raise DataError(
                    f"member {big.filename} declares {big.file_size} bytes (limit {MAX_MEMBER_BYTES})", where
                )
            if total > MAX_TOTAL_BYTES:
                raise DataError(f"members declare {total} bytes in all (limit {MAX_TOTAL_BYTES})", where)
            out = {}
            for info in infos:
                name = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
                with zf.open(info) as fh:
                    version = np.lib.format.read_magic(fh)
                    read = {
                        (1, 0): np.lib.format.read_array_header_1_0,
                        (2, 0): np.lib.format.read_array_header_2_0,
                    }.get(version)
                    if read is None:
                        raise DataError(f"field {name}: .npy version {version} is not supported", where)
                    shape, fortran, dtype = read(fh)
                    if dtype.hasobject:
                        raise DataError(f"field {name} holds Python objects (never unpickled)", where)
                    need = int(np.prod(shape, dtype=object)) * dtype.itemsize
                    if need > info.file_size:
                        raise DataError(
                            f"field {name} declares shape {shape} ({need} bytes) in a member of {info.file_size} bytes",
                            where,
                        )
                    arr = np.frombuffer(fh.read(need), dtype=dtype)
                    if arr.nbytes != need:
                        raise DataError(f"field {name} is truncated", where)
                    out[name] = arr.reshape(shape, order="F" if fortran else "C")
            return out
    except FileNotFoundError:
        raise DataError("no such file", where) from None
    except IsADirectoryError:
        raise DataError("is a folder, not a recording", where) from None
    except (
        zipfile.BadZipFile,
        zlib.error,
        EOFError,
        OSError,
        ValueError,
        NotImplementedError,
        RuntimeError,
        OverflowError,
    ) as e:
        raise DataError(f"not a gesturefsm recording (truncated or not an .npz): {str(e)[:120]}", where) from None


def _header(data: dict, where: str) -> dict:
    raw = data["header"]
    if raw.dtype != np.uint8 or raw.ndim != 1 or raw.size > MAX_HEADER_BYTES:
        raise DataError(f"header must be JSON bytes of at most {MAX_HEADER_BYTES}", where)
    from gesturefsm import jsonio

    header = jsonio.loads(raw.tobytes(), where)
    if not isinstance(header, dict):
        raise DataError(f"header must be a JSON object, got a {type(header).__name__}", where)
    return header


@content_errors(DataError, 0)
def load_recording(path: str | Path) -> tuple[list[Frame], dict]:
    """Frames and header of a native recording; :class:`DataError` names file and field."""
    path = Path(path)
    where = str(path)
    data = _read_npz(path, where)
    if "header" not in data:
        raise DataError("not a gesturefsm recording: no header", where)
    header = _header(data, where)
    if header.get("format") != FORMAT:
        raise DataError(f"header.format is {str(header.get('format'))[:40]!r}, expected {FORMAT!r}", where)
    if header.get("version") != VERSION:
        raise DataError(
            f"header.version {str(header.get('version'))[:20]!r} is not supported (this is version {VERSION})", where
        )
    for name, shape in _SHAPES.items():
        if name not in data:
            raise DataError(f"field {name} is missing", where)
        arr = data[name]
        if arr.ndim != len(shape) or any(s != -1 and s != a for s, a in zip(shape, arr.shape)):
            raise DataError(f"field {name} has shape {arr.shape}, expected {shape}", where)
        if arr.dtype.kind not in _KINDS.get(name, "fiu"):
            raise DataError(
                f"field {name} has type {arr.dtype}, expected {_kind_names(_KINDS.get(name, 'fiu'))}", where
            )
    n, m = len(data["frame_t"]), len(data["hand_frame"])
    if n > MAX_FRAMES:
        raise DataError(f"{n} frames is over the limit of {MAX_FRAMES}", where)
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
    if not isinstance(labels, list) or not all(isinstance(x, str) for x in labels):
        # a string would be split into characters
        raise DataError(f"header.labels must be a list of names, got {str(labels)[:40]!r}", where)
    lab = data["frame_label"]
    if len(lab) and (lab.max() >= len(labels) or lab.min() < -1):
        raise DataError("field frame_label points outside header.labels", where)
    for name in ("hand_id", "frame_id"):
        if len(data[name]) and np.abs(data[name].astype(float)).max() > 2**62:
            raise DataError(f"field {name} holds ids out of range", where)

    per_frame: list[list[Hand]] = [[] for _ in range(n)]
    vec = {name: data[name] for name in _VEC_FIELDS}
    for k in range(m):
        per_frame[int(data["hand_frame"][k])].append(
            Hand(
                int(data["hand_id"][k]),
                SIDES[int(data["hand_side"][k])],
                float(data["hand_confidence"][k]),
                vec["palm_position"][k],
                vec["palm_normal"][k],
                vec["palm_direction"][k],
                data["joints"][k],
                vec["palm_velocity"][k],
                vec["wrist"][k],
                vec["elbow"][k],
            )
        )
    frames = [
        Frame(
            float(data["frame_t"][i]),
            tuple(per_frame[i]),
            int(data["frame_id"][i]),
            bool(data["frame_independent"][i]),
            labels[lab[i]] if lab[i] >= 0 else None,
        )
        for i in range(n)
    ]
    return frames, header


def _kind_names(kinds: str) -> str:
    names = {"f": "float", "i": "int", "u": "unsigned int", "b": "bool"}
    return " or ".join(names[k] for k in kinds)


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
    raise DataError(f"unknown recording type {path.suffix!r} (expected {EXT}, .json or SHREC'17 .txt)", str(path))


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
            self._frames[self._i].independent or self._frames[self._i].timestamp - self._t0 <= t
        ):
            self._i += 1
        return self._frames[start : self._i]

    @property
    def done(self) -> bool:
        """True once every frame has been returned."""
        return self._i >= len(self._frames)
