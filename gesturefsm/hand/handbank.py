"""Real recorded hands for the simulated operator: one person's static poses, by pose name.

A bank holds, for each pose the operator can show (``grab``, ``open_hand``, ...),
that person's recorded frames of it, each as finger joints in the frame's own palm
axes (u forward, v towards the thumb, w out of the palm's inner side, metres,
relative to the palm centre) and the tracker's confidence. The synthetic hand
carries such joints onto its own palm position, orientation and motion
(:meth:`HandBank.at`), so the recognizer sees real fingers in a simulated task.

Datasets are read through a label map (dataset label -> pose name or ``none``),
as ``--labels`` reads them for evaluation::

    banks = load_banks("../shared/data/mmhgr", "examples/labels/mmhgr_hands.yaml")
    bank = banks[0]                       # user_01
    bank.poses                            # ('grab', 'open_hand', 'point', ...)
    local, confidence = bank.at("grab", t=1.23)

A folder of one person (``mmhgr/user_07``) gives one bank; a dataset folder with
``<user>/`` folders gives one bank per user.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from gesturefsm.errors import ConfigError, DataError
from gesturefsm.hand.dataset import DataFile, check_labels_seen, load_label_map, map_line, person_files
from gesturefsm.hand.frame import Hand
from gesturefsm.hand.handmodel import hand_axes
from gesturefsm.hand.poses import POSE_NAMES
from gesturefsm.hand.recording import load_any
from gesturefsm.hand.source import FrameSanitizer

NONE = "none"
DWELL_S = 0.1  # seconds from one recorded frame to the next while a pose is held


@dataclass(frozen=True)
class BankFrame:
    """One recorded hand: finger joints ``(5, 5, 3)`` in its palm axes (NaN where the tracker had
    none, e.g. mmhgr's carp joints) and its tracking confidence."""

    local: np.ndarray
    confidence: float


@dataclass
class HandBank:
    """One person's recorded frames of each pose (pose name -> frames, in recording order)."""

    name: str
    source: str
    frames: dict[str, list[BankFrame]] = field(default_factory=dict)
    labels: dict[str, list[str]] = field(default_factory=dict)  # pose -> the dataset labels it came from
    dwell_s: float = DWELL_S

    @property
    def poses(self) -> tuple[str, ...]:
        """The names of the poses the bank has frames of, sorted."""
        return tuple(sorted(self.frames))

    def has(self, pose: str) -> bool:
        """True when the bank has at least one frame of ``pose``."""
        return bool(self.frames.get(pose))

    def at(self, pose: str, t: float, phase: float = 0.0) -> tuple[np.ndarray, float]:
        """The hand shown at time ``t`` while holding ``pose``: the recorded frames in turn, one every
        ``dwell_s``, moving smoothly from one to the next (a held hand does not jump), and round
        again. ``phase`` (in frames) lets two operators with the same bank show different frames."""
        seq = self.frames[pose]
        x = t / self.dwell_s + phase
        i = int(np.floor(x))
        k = x - i
        a, b = seq[i % len(seq)], seq[(i + 1) % len(seq)]
        if k < 1e-9 or a is b:
            return a.local, a.confidence
        return (1 - k) * a.local + k * b.local, (1 - k) * a.confidence + k * b.confidence


def palm_local(hand: Hand) -> np.ndarray:
    """A hand's joints in its own palm axes, relative to the palm centre (side-independent:
    v points towards the thumb for left and right hands alike)."""
    axes = hand_axes(hand.palm_direction, hand.palm_normal, hand.side)
    return (hand.joints - hand.palm_position) @ axes


def _frames_of(path: Path) -> list[BankFrame]:
    """The usable hand of each frame of one recording: the right one (mirrored otherwise), most confident."""
    frames, _ = load_any(path)
    san = FrameSanitizer()
    out = []
    for f in frames:
        f = san(f)
        if f is None or not f.hands:
            continue
        hand = max(f.hands, key=lambda h: (h.side == "right", h.confidence))
        out.append(BankFrame(palm_local(hand), float(hand.confidence)))
    return out


def _label_map(labels) -> dict[str, str]:
    """label -> pose from a label map file (a :class:`LabelMap`, with its lines), a dict or None."""
    if labels is None:
        return {}
    if isinstance(labels, dict):
        return dict(labels)
    return load_label_map(labels)


def _files(root: Path) -> list[DataFile]:
    """A dataset folder (``<user>/`` folders) or one person's folder."""
    if not root.is_dir():
        raise DataError("hands: not a directory", str(root))
    return person_files(root)


def load_banks(root: str | Path, labels=None, dwell_s: float = DWELL_S) -> list[HandBank]:
    """One :class:`HandBank` per person under ``root``, poses named through ``labels`` (a label map
    file or dict: dataset label -> pose, or ``none`` to leave it out; unmapped labels keep their
    names and count when they are poses). A map naming a label no recording has, or a pose the
    operator cannot show, is a :class:`ConfigError` naming the map's line."""
    root = Path(root)
    return list(_load_cached(str(root.resolve()), _key(labels), dwell_s))


def _key(labels):
    if labels is None or isinstance(labels, (str, Path)):
        return None if labels is None else str(Path(labels).resolve())
    return tuple(sorted(labels.items()))


@lru_cache(maxsize=8)
def _load_cached(root: str, labels, dwell_s: float) -> tuple[HandBank, ...]:
    # studies load the same banks for every run of a worker: read them once
    label_map = _label_map(dict(labels) if isinstance(labels, tuple) else labels)
    files = _files(Path(root))
    seen = sorted({f.label for f in files})
    check_labels_seen(label_map, files, root)
    for label, pose in label_map.items():
        if pose != NONE and pose not in POSE_NAMES:
            where, line = map_line(label_map, label)
            raise ConfigError(
                f"label {label!r} maps to {pose!r}, not a pose the operator can show "
                f"(poses: {', '.join(POSE_NAMES)}, or none)",
                where,
                line,
            )
    banks: dict[str, HandBank] = {}
    for f in files:
        pose = label_map.get(f.label, f.label)
        if pose not in POSE_NAMES:
            continue
        bank = banks.setdefault(f.user, HandBank(f.user, str(Path(f.path).parent), dwell_s=dwell_s))
        got = _frames_of(f.path)
        if got:
            bank.frames.setdefault(pose, []).extend(got)
            bank.labels.setdefault(pose, []).append(f.label)
    if not banks:
        raise ConfigError(
            f"no recording in {root} shows a pose the operator can show "
            f"(labels there: {', '.join(seen)}; map them with a label map)",
            map_line(label_map, "")[0] if label_map else "<no label map>",
        )
    return tuple(banks[u] for u in sorted(banks))
