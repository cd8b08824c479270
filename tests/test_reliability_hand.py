"""The sanitizer checks geometry and time, so nothing impossible reaches the features."""

import dataclasses

import numpy as np
import pytest

from gesturefsm.hand.features import compute_features
from gesturefsm.hand.frame import Frame
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.source import FrameSanitizer
from gesturefsm.hand.synthetic import SyntheticHand, Variability


@pytest.fixture(scope="module")
def frames():
    src = SyntheticHand([{"pose": "open_hand", "hold": 0.7}], Variability(seed=1))
    out = [f for f in src if f.hands]
    assert len(out) >= 70
    return out[:70]


def _with(frame: Frame, **change) -> Frame:
    return Frame(frame.timestamp, (dataclasses.replace(frame.hands[0], **change),), frame.id)


@pytest.mark.parametrize(
    "change, reason",
    [
        ({"palm_direction": np.zeros(3)}, "palm_direction has length 0, not 1"),
        ({"palm_normal": np.zeros(3)}, "palm_normal has length 0, not 1"),
        ({"palm_normal": np.array([0.0, 1e-9, 0.0])}, "palm_normal has length 1e-09, not 1"),
        (
            {"palm_normal": np.array([0.0, 0.0, -1.0]), "palm_direction": np.array([0.0, 0.0, -1.0])},
            "palm_normal and palm_direction are not orthogonal (cos 1.00)",
        ),
    ],
)
def test_a_zero_or_degenerate_palm_vector_is_a_counted_skip_not_a_crash(frames, change, reason):
    pipe = HandPipeline()
    bad = _with(frames[1], **change)
    steps = [pipe.step(f) for f in (frames[0], bad, frames[2])]
    assert steps[1] is not None and steps[1].processed == {}  # the frame stays, the hand goes
    assert pipe.stats()["skipped"] == {"bad_geometry": 1}
    assert reason in pipe.sanitizer.counts.first_reason["bad_geometry"]


def test_a_bone_of_impossible_length_is_skipped(frames):
    joints = frames[0].hands[0].joints.copy()
    joints[1, 4] = joints[1, 3] + np.array([0.0, 0.5, 0.0])  # a 0.5 m index distal
    s = FrameSanitizer()
    out = s(_with(frames[0], joints=joints))
    assert out.hands == () and s.counts.skipped == {"bad_geometry": 1}
    assert "index distal bone is 0.50 m long (limit 0.12)" in s.counts.first_reason["bad_geometry"]


def test_features_of_a_zero_direction_hand_are_nan_not_zero_division(frames):
    h = dataclasses.replace(
        frames[0].hands[0],
        palm_direction=np.zeros(3),
        palm_normal=np.zeros(3),
        joints=np.zeros((5, 5, 3)),
        palm_position=np.zeros(3),
    )
    x = compute_features(h, np.zeros(3), np.zeros(3))  # used to raise ZeroDivisionError
    assert x.shape[0] > 100


def test_one_timestamp_far_in_the_future_is_one_skipped_frame(frames):
    jumped = list(frames)
    jumped[5] = Frame(frames[5].timestamp + 1000.0, frames[5].hands, frames[5].id)
    s = FrameSanitizer()
    kept = [f for f in jumped if s(f) is not None]
    assert len(kept) == 69 and s.counts.skipped == {"time_jump": 1}  # was 64 of 70 lost


def test_a_real_clock_jump_reanchors_after_one_skipped_frame(frames):
    moved = frames[:10] + [Frame(f.timestamp + 1000.0, f.hands, f.id) for f in frames[10:]]
    s = FrameSanitizer()
    kept = [f for f in moved if s(f) is not None]
    assert len(kept) == 69 and s.counts.skipped == {"time_jump": 1}
    assert kept[-1].timestamp == moved[-1].timestamp
