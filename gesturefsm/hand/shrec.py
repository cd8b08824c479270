"""Read SHREC'17 / DHG-14/28 skeleton folders (Intel RealSense, 22 joints) as a dataset.

Layout: ``gesture_G/finger_F/subject_S/essai_E/skeletons_world.txt`` and a listing
``*_gestures.txt`` at the top, one line per sequence ``G F S E label14 label28 n_frames``.
A skeleton file holds one line per frame (30 fps): 22 joints x (x, y, z) in metres,
in the order wrist, palm, then four joints per finger (base .. tip) from the thumb
to the pinky.

Mapping into our :class:`~gesturefsm.hand.frame.Frame` (sensor frame, metres):
- Axes: SHREC's world coordinates are already x towards the user's right, y up and
  z from the camera towards the user (a right hand with its palm to the camera has
  its thumb at -x and a palm normal pointing at -z, which only a right-handed frame
  with these axes gives), and so are the Leap's; the conversion is the identity.
  The origin stays at the camera, so positions are ~0.4 m deep in z, where a Leap
  hand is ~0.2 m up in y.
- Joints: a finger's four joints are our mcp, pip, dip, tip. The thumb's base is its
  CMC joint, which the Leap model calls the thumb's mcp, with a zero-length
  metacarpal: thumb carp = thumb mcp. The other fingers have no carp (NaN), as in mmhgr.
- ``wrist`` is joint 1, ``palm_position`` joint 2. ``palm_direction`` is the unit
  vector wrist -> middle mcp; ``palm_normal`` is (index mcp - pinky mcp) x direction,
  made orthogonal to the direction: out of the palm for a right hand (SHREC's are).
- One right hand per frame, confidence 1, timestamps i / 30 s.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from gesturefsm import inputfile
from gesturefsm.errors import DataError, OptionError
from gesturefsm.hand.frame import Frame, Hand

RATE_HZ = 30.0
SKELETON_FILE = "skeletons_world.txt"
LISTING_GLOB = "*_gestures.txt"
N_JOINTS = 22
# the shared train listing is 34 kB and its largest skeleton file 119 kB: a hundred times that and more
MAX_LISTING_BYTES = 16 * 2**20
MAX_SKELETON_BYTES = 16 * 2**20
GESTURES = (
    "grab",
    "tap",
    "expand",
    "pinch",
    "rotation_cw",
    "rotation_ccw",
    "swipe_right",
    "swipe_left",
    "swipe_up",
    "swipe_down",
    "swipe_x",
    "swipe_plus",
    "swipe_v",
    "shake",
)
FINGER_MODES = {1: "finger", 2: "hand"}  # finger_1: one finger, finger_2: the whole hand
CLASSES = (14, 28)


@dataclass(frozen=True)
class Sequence:
    """One line of a listing: where the skeletons are and what they show."""

    path: Path
    gesture: int  # 1..14
    finger: int  # 1 one finger, 2 whole hand
    subject: int
    essai: int
    frames: int
    listing: Path
    line: int

    def label(self, classes: int = 14) -> str:
        """The class name: ``swipe_up`` (14 classes) or ``swipe_up_hand`` (28: with the finger mode)."""
        name = GESTURES[self.gesture - 1]
        return name if classes == 14 else f"{name}_{FINGER_MODES[self.finger]}"


def listing_of(root: str | Path) -> Path | None:
    """The ``*_gestures.txt`` listing that makes ``root`` a SHREC folder, or None."""
    found = sorted(Path(root).glob(LISTING_GLOB))
    return found[0] if found else None


def _listing_text(listing: str | Path) -> str:
    return inputfile.read_text(listing, MAX_LISTING_BYTES, DataError, "SHREC'17 listing")


def read_listing(listing: str | Path) -> list[Sequence]:
    """Every sequence a listing names; a bad line or a missing skeleton file is a
    :class:`DataError` naming the listing and line."""
    listing = Path(listing)
    root = listing.parent
    out = []
    for i, raw in enumerate(_listing_text(listing).splitlines(), 1):
        if not raw.strip():
            continue
        parts = raw.split()
        try:
            g, f, s, e, l14, l28, n = (int(p) for p in parts)
        except ValueError:
            raise DataError(
                f"expected 7 integers 'gesture finger subject essai label14 label28 frames', got {raw.strip()!r}",
                str(listing),
                i,
            ) from None
        if not (1 <= g <= len(GESTURES)) or f not in FINGER_MODES or l14 != g or l28 != (g - 1) * 2 + f:
            raise DataError(
                f"gesture {g}, finger {f}, label14 {l14}, label28 {l28} do not fit "
                "1..14, 1..2, label14 = gesture, label28 = (gesture - 1) * 2 + finger",
                str(listing),
                i,
            )
        path = root / f"gesture_{g}" / f"finger_{f}" / f"subject_{s}" / f"essai_{e}" / SKELETON_FILE
        if not path.is_file():
            raise DataError(f"names {path.relative_to(root)}, which does not exist", str(listing), i)
        out.append(Sequence(path, g, f, s, e, n, listing, i))
    if not out:
        raise DataError("the listing names no sequence", str(listing))
    return out


def read_skeletons(path: str | Path) -> np.ndarray:
    """The joints of one skeleton file, ``(T, 22, 3)`` metres; a short or non-numeric line is a
    :class:`DataError` naming the file and line."""
    path = Path(path)
    text = inputfile.read_text(path, MAX_SKELETON_BYTES, DataError, "SHREC'17 skeleton file")
    rows = []
    for i, raw in enumerate(text.splitlines(), 1):
        if not raw.strip():
            continue
        parts = raw.split()
        if len(parts) != 3 * N_JOINTS:
            raise DataError(
                f"expected {3 * N_JOINTS} numbers ({N_JOINTS} joints x 3), got {len(parts)} (truncated?)", str(path), i
            )
        try:
            row = np.array([float(p) for p in parts])
        except ValueError as e:
            raise DataError(f"not a number: {e}", str(path), i) from None
        if not np.isfinite(row).all():
            raise DataError("a coordinate is not finite", str(path), i)
        rows.append(row)
    if not rows:
        raise DataError("no skeleton lines", str(path))
    return np.array(rows).reshape(-1, N_JOINTS, 3)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def hand_of(skeleton: np.ndarray, index: int = 0) -> Hand:
    """One frame's 22 joints ``(22, 3)`` as a right :class:`Hand` (see the module docstring)."""
    wrist, palm = skeleton[0], skeleton[1]
    joints = np.full((5, 5, 3), np.nan)
    joints[:, 1:] = skeleton[2:].reshape(5, 4, 3)
    joints[0, 0] = joints[0, 1]  # the thumb's metacarpal has zero length
    direction = _unit(joints[2, 1] - wrist)
    across = joints[1, 1] - joints[4, 1]
    normal = np.cross(across, direction)
    normal = _unit(normal - normal @ direction * direction)
    return Hand(index, "right", 1.0, palm.copy(), normal, direction, joints, wrist=wrist.copy())


@lru_cache(maxsize=8)
def _listed_frames(listing: str, mtime_ns: int) -> dict[tuple[int, ...], tuple[int, int]]:
    """(gesture, finger, subject, essai) -> (frames, line) of a listing's well-formed lines."""
    out = {}
    for i, raw in enumerate(_listing_text(listing).splitlines(), 1):
        parts = raw.split()
        if len(parts) == 7 and all(p.isdigit() for p in parts):
            g, f, s, e, _, _, n = map(int, parts)
            out[(g, f, s, e)] = (n, i)
    return out


def listed_frames(path: str | Path) -> tuple[int, Path, int] | None:
    """How many frames the folder's listing says a skeleton file has: (frames, listing, line),
    or None for a file outside a SHREC layout or not listed."""
    path = Path(path).resolve()
    parts = path.parts
    if len(parts) < 6:
        return None
    try:
        key = tuple(int(parts[-k].rsplit("_", 1)[1]) for k in (5, 4, 3, 2))
    except (IndexError, ValueError):
        return None
    listing = listing_of(path.parents[4])
    if listing is None:
        return None
    got = _listed_frames(str(listing), listing.stat().st_mtime_ns).get(key)
    return None if got is None else (got[0], listing, got[1])


def load_shrec(path: str | Path) -> tuple[list[Frame], dict]:
    """The frames of one ``skeletons_world.txt`` and a header (``rate_hz``, ``format``). A file with
    fewer or more frames than its folder's listing says (cut at a line's end, say) is a
    :class:`DataError`: a line cut in its middle is caught by :func:`read_skeletons`."""
    sk = read_skeletons(path)
    if (listed := listed_frames(path)) is not None and listed[0] != len(sk):
        n, listing, line = listed
        raise DataError(f"{len(sk)} skeleton lines, but {listing}:{line} lists {n} frames (cut short?)", str(path))
    frames = [Frame(i / RATE_HZ, (hand_of(s),), i) for i, s in enumerate(sk)]
    return frames, {"rate_hz": RATE_HZ, "static": False, "format": "shrec17"}


def classes_of(names) -> int | None:
    """14 or 28 when ``names`` are all SHREC'17 class names of that column, else None."""
    names = set(names)
    for n in CLASSES:
        if names and names <= {q for g in range(1, len(GESTURES) + 1) for q in _labels(g, n)}:
            return n
    return None


def _labels(gesture: int, classes: int) -> list[str]:
    name = GESTURES[gesture - 1]
    return [name] if classes == 14 else [f"{name}_{mode}" for mode in FINGER_MODES.values()]


def check_classes(classes: int) -> int:
    """``classes`` if it is 14 or 28 (the label columns of the listing)."""
    if classes not in CLASSES:
        raise OptionError("classes", f"must be 14 or 28, got {classes!r}")
    return classes
