"""One interface for every hand source, and the guard that cleans what they yield.

A source iterates :class:`Frame` objects, knows its nominal rate and closes
cleanly (it is a context manager). A :class:`SourceSpec` says which source and how;
:data:`SOURCES` holds, by the name the CLI's ``--source`` and scenario YAML use, the
builder that opens each source from a spec: an entry point of ``gesturefsm.sources``
(gesturefsm's own and any plugin's, see :mod:`gesturefsm.registry`).
:func:`open_source` is the one place a spec becomes a source.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable
from collections.abc import Callable, Iterator

import numpy as np

from gesturefsm.hand.frame import Frame
from gesturefsm.registry import Registry


@runtime_checkable
class HandSource(Protocol):
    """What every source provides."""

    rate_hz: float

    def __iter__(self) -> Iterator[Frame]: ...

    def close(self) -> None:
        """Release the device, file or connection."""


class SourceBase:
    """Context-manager plumbing shared by the concrete sources."""

    rate_hz: float = 100.0

    def close(self) -> None:
        """Nothing to release (sources that hold something override this)."""
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class SourceSpec:
    """Which hand source and how to open it, as the CLI flags, a scenario's ``operator.source``
    and code each say it. ``camera`` is a :class:`~gesturefsm.hand.camera.CameraConfig` (None: the
    default geometry); ``filter`` a one-euro spec (``one-euro:min_cutoff=1,beta=5``), ``"none"``,
    or None for the source's own default (camera sources filter)."""

    name: str = "synthetic"
    file: str | None = None  # a recording to replay, or a video
    script: str | None = None  # the synthetic hand's script (YAML); None: every shipped gesture
    seed: int = 0  # the synthetic hand's variability seed
    realtime: bool = False  # paced at the recorded (or the video's) timing
    index: int = 0  # which webcam
    reconnect: bool = False  # a webcam lost is reopened until it comes back
    camera: object | None = None
    model: str | None = None  # a MediaPipe hand_landmarker.task
    width: int | None = 640  # camera images scaled to this width first (None: as recorded)
    complexity: int = 1  # MediaPipe's hand model: 0 lite, 1 full
    filter: str | None = None

    @property
    def label(self) -> str:
        """What the source is, for a title or a log: ``replay run.npz``, ``webcam 0``."""
        if self.name == "webcam":
            return f"webcam {self.index}"
        if self.name == "leap":
            return "Leap Motion (live)"
        if self.name == "synthetic":
            return "synthetic hand"
        return f"{self.name} {self.file}" if self.file else self.name


@dataclass(frozen=True)
class SourceKind:
    """A registered source: how it opens from a spec, and whether it is a camera (its frames are
    images a detector reads: the dashboard runs it on the wall clock and reopens a lost one, and
    observers may show its pictures). An entry point may name a bare builder: not a camera."""

    open: Callable[[SourceSpec], HandSource]
    camera: bool = False


def _kind(obj, entry) -> SourceKind:
    return obj if isinstance(obj, SourceKind) else SourceKind(obj)


# name -> its kind: the entry points of ``gesturefsm.sources``
SOURCES: Registry[SourceKind] = Registry("source", "gesturefsm.sources", _kind)


def source_builder(name: str) -> Callable[[SourceSpec], HandSource]:
    """The builder registered as ``name``; else a :class:`~gesturefsm.errors.RegistryError`
    naming the closest source and every known one."""
    return SOURCES.get(name).open


def is_camera(name: str) -> bool:
    """True when the source ``name`` is a camera (see :class:`SourceKind`); False for an unknown name."""
    return name in SOURCES and SOURCES.get(name).camera


def camera_sources() -> list[str]:
    """The names of every camera source (each one's module imported to ask it)."""
    return [name for name in SOURCES.names() if is_camera(name)]


def file_source(file: str) -> str:
    """The source a file given alone asks for: a video by its suffix, else a recording to replay."""
    from gesturefsm.hand.videofiles import is_video

    return "video" if is_video(file) else "replay"


def filter_spec(text: str | None, src=None):
    """The position filter ``text`` asks for (``one-euro:...``; ``"none"``: no filter), else
    ``src``'s own default (camera sources filter), else None."""
    from gesturefsm.hand.filters import OneEuroConfig

    if text == "none":
        return None
    if text:
        return OneEuroConfig.parse(text)
    return getattr(src, "default_filter", None)


def open_source(spec: SourceSpec) -> HandSource:
    """The source ``spec`` asks for, opened by its registered builder."""
    return source_builder(spec.name)(spec)


@dataclass
class SkipCounts:
    """What the sanitizer dropped, by reason; nothing is dropped silently."""

    frames_in: int = 0
    frames_out: int = 0
    skipped: Counter = field(default_factory=Counter)
    first_reason: dict[str, str] = field(default_factory=dict)

    def skip(self, reason: str, detail: str) -> None:
        """Count one frame dropped for ``reason``, keeping the first ``detail`` of each reason."""
        self.skipped[reason] += 1
        self.first_reason.setdefault(reason, detail)

    def as_dict(self) -> dict:
        """Frames in and out and the skipped ones by reason, as a dict."""
        return {"frames_in": self.frames_in, "frames_out": self.frames_out, "skipped": dict(self.skipped)}


class FrameSanitizer:
    """Drop what later stages must never see, and count it.

    - a hand with NaN/inf or missing finger joints, or a bad side/confidence: the
      hand is dropped (``bad_hand``), the frame kept;
    - a hand of finite but impossible geometry (:meth:`Hand.geometry_problems`: a zero
      or degenerate palm normal or direction, the two not orthogonal, a bone longer
      than a hand's): the hand is dropped (``bad_geometry``), the frame kept;
    - a timestamp that is not finite, repeats, or goes backwards: the frame is
      dropped (``duplicate_timestamp`` / ``backwards_timestamp`` / ``bad_timestamp``);
    - a timestamp more than ``max_jump_s`` ahead of the last: that frame is dropped
      (``time_jump``) and the stream carries on from the last good time; if the next
      frame follows the jumped one, the stream really moved on and re-anchors there (so one
      timestamp 1000 s ahead does not make every later frame "backwards").
    Independent (static) frames carry no time order, so only hands are checked.
    """

    def __init__(self, max_jump_s: float = 10.0) -> None:
        self.counts = SkipCounts()
        self.max_jump_s = max_jump_s
        self._last_t = -np.inf
        self._jumped: float | None = None  # time of a frame dropped for jumping ahead

    def __call__(self, frame: Frame) -> Frame | None:
        c = self.counts
        c.frames_in += 1
        if not frame.independent:
            t = frame.timestamp
            if not np.isfinite(t):
                c.skip("bad_timestamp", f"frame {frame.id}: timestamp {t!r}")
                return None
            if t == self._last_t:
                c.skip("duplicate_timestamp", f"frame {frame.id}: t={t}")
                return None
            if t < self._last_t:
                c.skip("backwards_timestamp", f"frame {frame.id}: t={t} after {self._last_t}")
                return None
            if t - self._last_t > self.max_jump_s and self._last_t > -np.inf:
                if self._jumped is None or not 0 < t - self._jumped <= self.max_jump_s:
                    self._jumped = t
                    c.skip("time_jump", f"frame {frame.id}: t={t} is {t - self._last_t:.3g} s after {self._last_t}")
                    return None
                # the frame after a jump follows it: the clock really moved on, re-anchor here
            self._jumped = None
            self._last_t = t
        good = []
        for hand in frame.hands:
            problems = hand.problems()
            if problems:
                c.skip("bad_hand", f"frame {frame.id} hand {hand.id}: {'; '.join(problems)}")
                continue
            problems = hand.geometry_problems()
            if problems:
                c.skip("bad_geometry", f"frame {frame.id} hand {hand.id}: {'; '.join(problems)}")
            else:
                good.append(hand)
        if len(good) != len(frame.hands):
            frame = Frame(frame.timestamp, tuple(good), frame.id, frame.independent, frame.label)
        c.frames_out += 1
        return frame


def sanitized(frames, sanitizer: FrameSanitizer | None = None) -> Iterator[Frame]:
    """Yield the frames that pass ``sanitizer`` (a new one when not given)."""
    sanitizer = sanitizer or FrameSanitizer()
    for frame in frames:
        out = sanitizer(frame)
        if out is not None:
            yield out
