"""One hand-landmark set for learned models, whatever tracked the hand (spec: docs/landmarks.md).

``hand21``: the wrist plus four joints per finger, thumb to pinky, in MediaPipe's
order (0 wrist; 1-4 thumb CMC, MCP, IP, tip; 5-8 index MCP, PIP, DIP, tip; 9-12
middle; 13-16 ring; 17-20 pinky). From our :class:`~gesturefsm.hand.frame.Hand` it is
``wrist`` then ``joints[f, 1:5]`` for each finger ``f``: the Leap's mcp, pip, dip and
tip (its thumb "mcp" is the CMC joint), SHREC's 4 joints a finger (its palm point is
dropped), MediaPipe's 21 landmarks one to one. The carp joints are left out because
only the Leap has them.

Units and axes: one *hand size* is the median wrist -> middle-MCP distance over the
window (the one rigid length every tracker gives). :func:`normalised` puts a window
in the sensor's axes (x right, y up, z towards the user; every source converts to
them) with the origin at the window's mean wrist and hand-size units, so a swipe
keeps its direction and a small hand looks like a large one. :func:`hand_axes` and
:func:`local` give the hand's own frame (x across the knuckles towards the index,
y out of the back of the hand, z towards the fingers), which removes the hand's
orientation too, for models of shape alone.
"""

from __future__ import annotations

import numpy as np

from gesturefsm.errors import ConfigError, DataError
from gesturefsm.hand.frame import FINGERS, Hand

LANDMARK_SET = "hand21"
VERSION = 1
_JOINT_NAMES = {0: ("cmc", "mcp", "ip", "tip")}
NAMES = ("wrist",) + tuple(
    f"{finger}_{j}" for f, finger in enumerate(FINGERS) for j in _JOINT_NAMES.get(f, ("mcp", "pip", "dip", "tip"))
)
WRIST, MIDDLE_MCP = 0, 9
PAIRS = np.triu_indices(len(NAMES), 1)  # 210 joint pairs, for distance features


def describe() -> dict:
    """What a model card records about the landmarks it was trained on."""
    return {
        "set": LANDMARK_SET,
        "version": VERSION,
        "names": list(NAMES),
        "units": "hand sizes (median wrist to middle MCP)",
        "axes": "sensor: x right, y up, z towards the user",
    }


def check_card(lm, where: str, made: str = "trained on", redo: str = "retrain the model") -> None:
    """A :class:`ConfigError` at ``where`` unless a model card's ``landmarks`` entry ``lm`` is the set
    this code makes (:func:`describe`): its name, version and point names."""
    mine = describe()
    if isinstance(lm, dict) and all(lm.get(k) == mine[k] for k in ("set", "version", "names")):
        return
    got = f"{lm.get('set')!r} version {lm.get('version')!r}" if isinstance(lm, dict) else repr(lm)
    raise ConfigError(
        f"card.json: {made} landmark set {got}, but this code makes {mine['set']!r} version "
        f"{mine['version']} ({len(mine['names'])} points); {redo}",
        where,
    )


def _wrists(joints: np.ndarray, wrist: np.ndarray, palm: np.ndarray | None) -> np.ndarray:
    """The wrist where the tracker gives one; else the mean of the fingers' carp joints (Leap: about
    at the wrist); else the palm mirrored through itself away from the middle knuckle."""
    out = np.array(wrist, float, copy=True)
    bad = ~np.isfinite(out).all(-1)
    if bad.any():
        carp = joints[bad][:, 1:, 0]
        with np.errstate(invalid="ignore"):
            est = np.nanmean(np.where(np.isfinite(carp), carp, np.nan), axis=1) if carp.size else carp[:, 0]
        if palm is not None:
            back = 2 * palm[bad] - joints[bad][:, 2, 1]
            est = np.where(np.isfinite(est), est, back)
        out[bad] = est
    return out


def points(joints: np.ndarray, wrist: np.ndarray, palm: np.ndarray | None = None) -> np.ndarray:
    """``joints`` (..., 5, 5, 3) and ``wrist`` (..., 3) -> landmarks (..., 21, 3), same units and axes."""
    joints = np.asarray(joints, float)
    flat_j = joints.reshape(-1, 5, 5, 3)
    flat_w = _wrists(
        flat_j,
        np.asarray(wrist, float).reshape(-1, 3),
        None if palm is None else np.asarray(palm, float).reshape(-1, 3),
    )
    out = np.concatenate([flat_w[:, None], flat_j[:, :, 1:].reshape(-1, 20, 3)], axis=1)
    return out.reshape(joints.shape[:-3] + (21, 3))


def from_hand(hand: Hand) -> np.ndarray:
    """One hand's landmarks ``(21, 3)``, metres, sensor frame."""
    return points(hand.joints, hand.wrist, hand.palm_position)


def from_track(track) -> np.ndarray:
    """A :class:`~gesturefsm.recognize.dynamic.trajectory.Track`'s landmarks ``(T, 21, 3)`` (metres, sensor frame)."""
    if track.joints is None:
        raise DataError("this track has no joints (made before landmark models); rebuild it with Track.from_hands")
    p = points(track.joints, track.wrist, track.palm)
    if not np.isfinite(p).all():
        raise DataError("the hand lacks joints the hand21 landmarks need (wrist or finger joints)")
    return p


def hand_size(p: np.ndarray) -> float:
    """Median wrist -> middle-MCP distance of landmarks ``(T, 21, 3)``."""
    d = p[:, MIDDLE_MCP] - p[:, WRIST]
    # np.median's value from a sort of the few lengths: np.median itself costs ~30 us a call, a
    # tenth of a live query's landmark work
    s = np.sort(np.sqrt(np.einsum("ij,ij->i", d, d)))
    n = len(s)
    med = s[n // 2] if n % 2 else (s[n // 2 - 1] + s[n // 2]) / 2
    return max(float(med), 1e-6)


def centre_and_size(p: np.ndarray) -> tuple[np.ndarray, float]:
    """The origin (the mean wrist, ``(3,)``) and unit (:func:`hand_size`) :func:`normalised` uses."""
    return p[:, WRIST].mean(0), hand_size(p)


def normalised(p: np.ndarray) -> np.ndarray:
    """A window of landmarks ``(T, 21, 3)`` about its mean wrist, in hand sizes, sensor axes."""
    centre, size = centre_and_size(p)
    return (p - centre) / size


def hand_axes(p: np.ndarray) -> np.ndarray:
    """The hand's own axes per frame, ``(T, 3, 3)``, rows x (pinky -> index knuckle, made orthogonal),
    y (x cross z: the back of a right hand, the palm side of a left one), z (wrist -> middle knuckle)."""
    z = p[:, MIDDLE_MCP] - p[:, WRIST]
    z /= np.maximum(np.linalg.norm(z, axis=-1, keepdims=True), 1e-9)
    x = p[:, 5] - p[:, 17]
    x -= (x * z).sum(-1, keepdims=True) * z
    x /= np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-9)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


def local(p: np.ndarray) -> np.ndarray:
    """Landmarks ``(T, 21, 3)`` in each frame's hand axes, about the wrist, in hand sizes."""
    r = hand_axes(p)
    return np.einsum("tij,tkj->tki", r, p - p[:, WRIST : WRIST + 1]) / hand_size(p)


def distances(p: np.ndarray) -> np.ndarray:
    """Joint-collection distances (DD-Net): every pair's distance per frame, ``(T, 210)``."""
    d = p[:, PAIRS[0]] - p[:, PAIRS[1]]
    return np.sqrt((d * d).sum(-1))
