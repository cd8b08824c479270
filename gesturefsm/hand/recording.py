"""The native recording format (spec: docs/recording-format.md), version 1.

One ``.npz`` file (numpy's zip of arrays, read with ``allow_pickle=False``) per
recording: frame arrays, hand arrays indexed by frame, and a JSON header. Values
are float64 in SI units, so a save/load round trip is exact.

Writing is crash-safe (:class:`RecordingWriter`): frames go to ``<name>.npz.part``
as they arrive, in checksummed chunks flushed to disk (every 100 frames or second);
a complete recording becomes ``<name>.npz`` by an atomic rename. After a crash the
``.part`` keeps every complete chunk: :func:`recover` turns it into a recording.
Each chunk's record says where its frames start and how many there are, under a CRC
of its own, so a damaged chunk costs only its frames: the reader skips it (or
re-synchronises on the next record's magic) and counts exactly what was lost.
An existing recording is never replaced unless ``overwrite`` is asked for.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import struct
import time
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Callable, Iterable, Iterator

import numpy as np

from gesturefsm import inputfile
from gesturefsm.errors import CONTENT_ERRORS, DataError, content_errors
from gesturefsm.hand.frame import Frame, Hand, SIDES
from gesturefsm.hand.source import SourceBase, SourceSpec

FORMAT = "gesturefsm-recording"
VERSION = 1
EXT = ".npz"
PART = ".part"  # a recording being written: <name>.npz.part (a journal of chunks)
JOURNAL = "gesturefsm-recording-journal"
JOURNAL_VERSION = 2  # version 1 records had no frame counts, so a damaged chunk ended the recovery
# magic, payload bytes, index of the chunk's first frame, its frames, CRC-32 of the payload,
# CRC-32 of the 32 bytes before it (a record whose header is intact is skipped exactly)
_RECORD = struct.Struct("<8sQQIII")
_MAGIC = b"GFSMJRN2"
_VEC_FIELDS = ("palm_position", "palm_normal", "palm_direction", "palm_velocity", "wrist", "elbow")
MAX_FRAMES = 2_000_000  # 5.5 hours at 100 Hz (a 20 M-frame file took 5 GB)
MAX_MEMBER_BYTES = 1 << 30  # one array, uncompressed, as the zip declares it
MAX_TOTAL_BYTES = 2 << 30  # all arrays together
MAX_HEADER_BYTES = 1 << 20
MAX_FILE_BYTES = MAX_TOTAL_BYTES  # a recording or journal on disk (compressed: never larger than its arrays)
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
        self._record(json.dumps({"format": JOURNAL, "version": JOURNAL_VERSION, "meta": meta}).encode(), 0)

    def _record(self, payload: bytes, frames: int) -> None:
        head = _RECORD.pack(_MAGIC, len(payload), self.frames_written, frames, zlib.crc32(payload), 0)
        head = head[:-4] + struct.pack("<I", zlib.crc32(head[:-4]))
        self._fh.write(head + payload)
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
        self._record(buf.getvalue(), len(self._buffer))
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
            return
        with contextlib.suppress(OSError):  # the frames in memory are good: on disk, recover() keeps them
            self.flush()
        self._fh.close()  # the .part keeps every chunk written: recover() makes a recording of it
        if self.frames_written == 0:  # a source that failed to start: nothing to recover, nothing in the way
            self.part.unlink(missing_ok=True)


@dataclass
class Journal:
    """What a journal holds: its meta (``{}`` if its first record is lost), how many chunks and frames
    were kept, and what could not be kept (frames, chunks, bytes)."""

    meta: dict
    chunks: int = 0
    frames: int = 0
    frames_lost: int = 0
    chunks_lost: int = 0
    bytes_lost: int = 0
    meta_lost: bool = False
    problems: list[str] = field(default_factory=list)  # one line per chunk skipped, at most a few
    frames_expected: int = 0  # what the intact record headers account for

    @property
    def complete(self) -> bool:
        """True when every byte of the journal went into a kept chunk (nothing to keep it for)."""
        return not (self.frames_lost or self.chunks_lost or self.bytes_lost or self.meta_lost)

    def lose(self, problem: str, chunk: bool = True) -> None:
        """Count a chunk (or, ``chunk=False``, a stretch of damaged bytes) that could not be kept."""
        self.chunks_lost += chunk
        if len(self.problems) < 5:
            self.problems.append(problem)


def _records(data, journal: Journal) -> Iterator[tuple[int, int, int, bytes | None]]:
    """(offset, first frame, frames, payload or None when its CRC fails) of every record whose
    header is intact; a stretch of damaged bytes is counted in ``journal`` and skipped up to the
    next record's magic. ``data`` is the journal's bytes, or a memory map of them."""
    pos, size = 0, _RECORD.size
    while pos + size <= len(data):
        magic, n, first, frames, crc, head_crc = _RECORD.unpack_from(data, pos)
        if magic != _MAGIC or zlib.crc32(data[pos : pos + size - 4]) != head_crc:
            nxt = data.find(_MAGIC, pos + 1)
            end = len(data) if nxt < 0 else nxt
            journal.lose(f"bytes {pos}-{end}: not a record (damaged), skipped", chunk=False)
            pos = end
            continue
        payload = data[pos + size : pos + size + n]
        journal.frames_expected = max(journal.frames_expected, first + frames)
        if len(payload) != n:
            journal.lose(f"chunk at byte {pos} (frames {first}-{first + frames}): cut short")
            return
        yield pos, first, frames, payload if zlib.crc32(payload) == crc else None
        pos += size + n
        _forget(data, pos)
    if pos < len(data):
        journal.lose(f"byte {pos}: a record cut short before its header ended", chunk=False)


def _forget(data, upto: int) -> None:
    """Let the kernel drop the pages of a memory-mapped journal before ``upto``: read once, they
    would otherwise stay resident, and a recovery would hold the whole file after all."""
    import mmap

    if isinstance(data, mmap.mmap) and hasattr(mmap, "MADV_DONTNEED"):
        end = upto - upto % mmap.PAGESIZE
        if end > 0:
            data.madvise(mmap.MADV_DONTNEED, 0, end)


def _timed(arrays: dict) -> np.ndarray:
    """The times of a chunk's timed frames (independent frames carry none)."""
    return np.asarray(arrays["frame_t"], float)[~np.asarray(arrays["frame_independent"], bool)]


def _replays(arrays: dict, after_t: float) -> str | None:
    """Why a chunk would not replay in full (None: it would): its timed frames' times must be
    finite and increase, from after ``after_t``, as the reader's sanitizer asks."""
    t = _timed(arrays)
    if not np.isfinite(t).all():
        return "timestamps not finite"
    if len(t) and (t[0] <= after_t or (np.diff(t) <= 0).any()):
        return "timestamps that do not increase"
    return None


def _read_journal(part: Path, keep: Callable[[dict], None]) -> Journal:
    """Hand ``keep`` every chunk of a journal that replays, in order, and account for the rest:
    a chunk whose CRC or contents fail, one that repeats or comes before frames already kept, one
    whose times do not follow, and whatever would take the recording past :data:`MAX_FRAMES`.
    The journal is read through a memory map: one chunk at a time is in memory, not the file."""
    import mmap

    where = str(part)
    fh, size = inputfile.open_regular(part, MAX_FILE_BYTES, DataError, "recording journal")
    with fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) if size else contextlib.nullcontext(b"") as data:
        return _scan_journal(data, where, keep)


def _scan_journal(data, where: str, keep: Callable[[dict], None]) -> Journal:
    if data.find(_MAGIC) < 0:  # anywhere: a damaged first record must not cost the chunks after it
        if data[:8] == b"GFSMCHNK":
            raise DataError("a version 1 journal (recorded by an older gesturefsm): recover it with that one", where)
        raise DataError("not a recording journal, or cut before its first record", where)
    from gesturefsm import jsonio

    journal = Journal({})
    kept_bytes, next_first, last_t = 0, 0, -np.inf
    for k, (pos, first, frames, payload) in enumerate(_records(data, journal)):
        if k == 0:  # the header record, if it survived
            intact = pos == 0 and payload is not None and frames == 0
            head = jsonio.loads(payload, where) if intact else None
            if isinstance(head, dict) and head.get("format") == JOURNAL and isinstance(head.get("meta"), dict):
                journal.meta = head["meta"]
                kept_bytes += _RECORD.size + len(payload)
                continue
            if intact:  # its CRC holds, so it is what was written: not our journal
                raise DataError(f"not a {JOURNAL}", where)
            journal.meta_lost = True
            journal.problems.append("the journal's header record is damaged: the recording's meta is lost")
            if frames == 0:
                continue
        span = f"chunk at byte {pos} (frames {first}-{first + frames})"
        if payload is None:
            journal.lose(f"{span}: CRC mismatch, skipped")
            continue
        if first < next_first:  # a chunk written twice, or out of place: its frames are had, or come too late
            journal.lose(f"{span}: repeats or comes before frames already kept, skipped")
            continue
        if journal.frames + frames > MAX_FRAMES:
            journal.lose(f"{span}: past the reader's limit of {MAX_FRAMES} frames, not kept")
            continue
        try:
            arrays = _read_npz(payload, where)
            if "header" not in arrays:
                raise DataError("no header", where)
            labels = _check_arrays(arrays, _header(arrays, where), where)
            if len(arrays["frame_t"]) != frames:
                raise DataError(f"holds {len(arrays['frame_t'])} frames, its record says {frames}", where)
            why = _replays(arrays, last_t)
            if why is not None:
                raise DataError(why, where)
        except (DataError, *CONTENT_ERRORS) as e:  # the net the loader has too (content_errors)
            why = e.message if isinstance(e, DataError) else f"{type(e).__name__}: {str(e)[:60]}"
            journal.lose(f"{span}: {why}, skipped")
            continue
        arrays["labels"] = labels
        keep(arrays)
        timed = _timed(arrays)
        last_t = float(timed[-1]) if len(timed) else last_t
        next_first = first + frames
        journal.chunks += 1
        journal.frames += frames
        kept_bytes += _RECORD.size + len(payload)
    # a skipped stretch of bytes held frames too: the next intact header's first frame says how many
    journal.frames_lost = max(journal.frames_expected - journal.frames, 0)
    journal.bytes_lost = len(data) - kept_bytes
    return journal


class _Spool:
    """The kept chunks, array by array, appended to files of their own in a temporary folder, so a
    recording of any length is assembled in the memory of one chunk."""

    def __init__(self, folder: Path):
        empty, _ = _arrays([])
        self.dtypes = {name: empty[name].dtype for name in _SHAPES}
        self.rows = dict.fromkeys(_SHAPES, 0)
        self.files = {name: open(folder / f"{name}.bin", "wb") for name in _SHAPES}
        self.labels: dict[str, int] = {}  # name -> index, in the order first seen
        self.frames = 0

    def keep(self, chunk: dict) -> None:
        """Append one chunk: its hands' frame indices moved past the frames before it, its labels
        renumbered into the recording's."""
        remap = np.array(
            [self.labels.setdefault(name, len(self.labels)) for name in chunk["labels"]] + [-1], dtype=np.int64
        )
        for name in _SHAPES:
            a = np.asarray(chunk[name])
            if name == "hand_frame":
                a = a + self.frames
            elif name == "frame_label":
                a = remap[a]  # -1 indexes the appended -1
            a = np.ascontiguousarray(a, dtype=self.dtypes[name])
            self.files[name].write(a.tobytes())
            self.rows[name] += len(a)
        self.frames += len(chunk["frame_t"])

    def write_npz(self, out, header: dict) -> None:
        """The recording as numpy's zip of arrays, each streamed from its file in blocks."""
        for fh in self.files.values():
            fh.close()
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED, allowZip64=True) as z:
            for name in _SHAPES:
                shape = (self.rows[name], *_SHAPES[name][1:])
                with z.open(f"{name}.npy", "w", force_zip64=True) as member:
                    np.lib.format.write_array_header_1_0(
                        member,
                        {
                            "descr": np.lib.format.dtype_to_descr(self.dtypes[name]),
                            "fortran_order": False,
                            "shape": shape,
                        },
                    )
                    with open(self.files[name].name, "rb") as src:
                        while block := src.read(1 << 20):
                            member.write(block)
            raw = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
            with z.open("header.npy", "w") as member:
                np.lib.format.write_array(member, raw, allow_pickle=False)


def finish(part: str | Path, path: str | Path, overwrite: bool = False, **extra) -> tuple[Path, dict]:
    """Turn the journal ``part`` into the recording ``path`` (every chunk that replays: see
    :func:`_read_journal`), in bounded memory. The journal is removed only when all of it went into
    the recording and the recording reads back whole; otherwise it is kept for another try. Returns
    the path and an account: ``frames``, ``chunks`` kept, ``frames_lost``, ``chunks_lost``,
    ``lost_bytes``, ``part_kept``, ``problems``."""
    import tempfile

    part, path = Path(part), Path(path)
    with tempfile.TemporaryDirectory(dir=path.parent, prefix=".recover-") as tmpdir:
        spool = _Spool(Path(tmpdir))
        try:
            journal = _read_journal(part, spool.keep)
        finally:
            for fh in spool.files.values():
                fh.close()
        header = {
            "format": FORMAT,
            "version": VERSION,
            "units": {"length": "m", "time": "s"},
            "axes": "leap (x right, y up, z towards the user)",
            "labels": list(spool.labels),
            "frames": spool.frames,
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            **journal.meta,
            **extra,
        }
        if not journal.complete:
            header["frames_lost"] = journal.frames_lost
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "wb") as fh:
            spool.write_npz(fh, header)
            fh.flush()
            os.fsync(fh.fileno())
    whole = _reads_back(tmp, spool.frames)
    if overwrite:
        os.replace(tmp, path)
    else:
        try:
            os.link(tmp, path)  # fails if path appeared meanwhile: never replace a recording unasked
        except FileExistsError:
            tmp.unlink()
            raise DataError("already exists (pass --overwrite to replace it)", str(path)) from None
        tmp.unlink()
    if whole is not None:
        journal.problems.append(f"the recording does not read back whole ({whole}): the journal is kept")
    if journal.complete and whole is None:
        part.unlink()
    return path, {
        "frames": spool.frames,
        "chunks": journal.chunks,
        "frames_lost": journal.frames_lost,
        "chunks_lost": journal.chunks_lost,
        "lost_bytes": journal.bytes_lost,
        "part_kept": part.exists(),
        "problems": journal.problems,
    }


def _reads_back(path: Path, frames: int) -> str | None:
    """Why the recording at ``path`` would not read back whole (None: it would), from its zip's
    members and their array headers alone (the arrays are not loaded)."""
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
            missing = [f"{n}.npy" for n in [*_SHAPES, "header"] if f"{n}.npy" not in names]
            if missing:
                return f"no {missing[0]}"
            for name in _SHAPES:
                with z.open(f"{name}.npy") as member:
                    version = np.lib.format.read_magic(member)
                    read_header = {(1, 0): np.lib.format.read_array_header_1_0}.get(
                        version, np.lib.format.read_array_header_2_0
                    )
                    shape, _, _ = read_header(member)
                if name.startswith("frame_") and shape[0] != frames:
                    return f"{name} holds {shape[0]} rows, not {frames}"
    except (zipfile.BadZipFile, ValueError, OSError) as e:
        return str(e)[:80]
    return None if frames <= MAX_FRAMES else f"{frames} frames, over the limit of {MAX_FRAMES}"


def recover(folder: str | Path, overwrite: bool = False) -> list[dict]:
    """Every ``*.npz.part`` under ``folder`` made into its recording (header ``recovered: true``):
    every chunk whose CRC and contents are valid is kept, a bad one skipped. One entry per journal:
    ``part``, ``path`` and the account of :func:`finish`, or ``error``."""
    out = []
    for part in sorted(Path(folder).rglob(f"*{EXT}{PART}")):
        final = part.with_name(part.name[: -len(PART)])
        if final.exists() and not overwrite:  # a .part kept by an earlier recovery that lost frames
            out.append(
                {
                    "part": str(part),
                    "error": f"{part}: {final.name} already exists (recovered before?): delete the .part once "
                    "you are done with it, or pass --overwrite to recover it again",
                }
            )
            continue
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
        if isinstance(source, bytes):
            opened = io.BytesIO(source)
        else:  # a regular file within the limit: never /dev/zero, a FIFO or a sparse giant
            opened, _ = inputfile.open_regular(source, MAX_FILE_BYTES, DataError, "recording")
        with opened, zipfile.ZipFile(opened) as zf:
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


def _check_arrays(data: dict[str, np.ndarray], header: dict, where: str) -> list[str]:
    """Check a recording's (or a journal chunk's) arrays against each other and ``header``: every
    field there with its shape and type, rows that match, indices that point inside; returns the
    labels ``frame_label`` indexes."""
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

    return labels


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
    labels = _check_arrays(data, header, where)
    lab = data["frame_label"]
    n, m = len(data["frame_t"]), len(data["hand_frame"])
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


def file_kinds() -> str:
    """Every kind of file a source reads, for the message about one it does not."""
    from gesturefsm.hand.videofiles import VIDEO_SUFFIXES

    return f"a recording ({EXT}, leapjs .json, SHREC'17 .txt) or a video ({', '.join(sorted(VIDEO_SUFFIXES))})"


def open_replay(spec: SourceSpec) -> ReplaySource:
    """The recording ``spec.file`` replayed: one that exists, of a kind some source reads; else a
    :class:`ConfigError` saying what is read."""
    from gesturefsm.errors import ConfigError

    if not spec.file:
        raise ConfigError("--source replay needs --file RECORDING", "--file")
    p = Path(spec.file)
    if p.is_dir():
        raise ConfigError(f"is a folder; give one file: {file_kinds()}", spec.file)
    if p.exists() and p.suffix.lower() not in (EXT, ".json", ".txt"):
        what = f"suffix {p.suffix!r}" if p.suffix else "no suffix"
        raise ConfigError(f"not a kind of file gesturefsm reads ({what}); give {file_kinds()}", spec.file)
    return ReplaySource(spec.file, realtime=spec.realtime)
