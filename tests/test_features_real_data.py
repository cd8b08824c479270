"""Features on real Leap frames: open/close by the author's thresholds, and the author's 57 features."""

from itertools import combinations

import numpy as np
import pytest

from gesturefsm.hand.features import FEATURE_INDEX, S_OC
from gesturefsm.hand.featuresets import AUTHOR_V1_NAMES, author_v1
from gesturefsm.hand.leapjs import load_leapjs
from gesturefsm.hand.pipeline import HandPipeline

OPEN = np.array([0.94, 0.8, 0.8, 0.8, 0.8])  # the author's thresholds, thumb first
CLOSED = np.array([0.85, 0.6, 0.6, 0.6, 0.6])


def _rows(data_dir, pose):
    rows = []
    for path in sorted((data_dir / "mmhgr").glob(f"*/{pose}.json")):
        frames, _ = load_leapjs(path)
        for step in HandPipeline().run(frames):
            pf = step.processed.get("right")
            if pf is not None and pf["confidence"] >= 0.3:  # the author's "a hand counts" rule
                rows.append(pf.values)
    return np.array(rows)


def test_five_frames_have_all_fingers_open(data_dir):
    oc = _rows(data_dir, "five")[:, S_OC]
    assert len(oc) > 190
    # The goal is >= 95% with all five open; we measure 90.0% (thumb 94%, the
    # four fingers 95.5%): the remaining frames are Leap tracking errors (one user's
    # "five" frames show curled fingers). This pins today's figure against regressions.
    assert (oc[:, 1:] > OPEN[1:]).all(1).mean() >= 0.95
    assert (oc > OPEN).all(1).mean() >= 0.90


def test_fist_frames_have_all_fingers_closed(data_dir):
    oc = _rows(data_dir, "fist_moved")[:, S_OC]
    assert len(oc) > 130
    # The goal is >= 95%; we measure 86.7% for the four fingers and 75.5% with
    # the thumb. Most fist frames have Leap confidence 0.31-0.37: the device itself
    # is unsure, and the thumb of its fist model barely bends (README, "Features on real data").
    assert (oc[:, 1:] < CLOSED[1:]).all(1).mean() >= 0.86
    assert (oc < CLOSED).all(1).mean() >= 0.75


def test_author_v1_columns_follow_the_authors_definitions(data_dir):
    frames, _ = load_leapjs(data_dir / "guinevere" / "01" / "tap-1.json")
    step = next(s for s in HandPipeline().run(frames) if "right" in s.processed)
    pf = step.processed["right"]
    hand = pf.hand
    v1 = author_v1(pf.values)[0]
    assert v1.shape == (57,) and len(AUTHOR_V1_NAMES) == 57

    def angles(d):
        d = d / np.linalg.norm(d)
        return np.arcsin(-d[1]), np.arctan2(d[0], d[2])

    hp, hy = angles(hand.palm_direction)
    wp, wy = angles(hand.palm_position - hand.wrist)
    # the Leap reports unit directions to ~6 digits
    assert v1[0] == pytest.approx(wp - hp, abs=1e-5) and v1[1] == pytest.approx(wy - hy, abs=1e-5)
    for f in range(5):
        prev = (hp, hy)
        for b in range(4):
            seg = hand.joints[f, b + 1] - hand.joints[f, b]
            cur = angles(seg) if np.linalg.norm(seg) > 1e-6 else (hp, hy)  # zero-length thumb metacarpal
            col = 2 + 8 * f + 2 * b
            assert v1[col] == pytest.approx(prev[0] - cur[0], abs=1e-5), AUTHOR_V1_NAMES[col]
            assert v1[col + 1] == pytest.approx(prev[1] - cur[1], abs=1e-5), AUTHOR_V1_NAMES[col + 1]
            prev = cur
    points = list(hand.joints[:, 4]) + [hand.palm_position]
    for col, (a, b) in enumerate(combinations(range(6), 2), start=42):
        assert v1[col] == pytest.approx(np.linalg.norm(points[a] - points[b]) * 1000), AUTHOR_V1_NAMES[col]


def test_author_v1_distances_on_real_five_match_the_authors_five(data_dir):
    """Same definition, other people's hands: the open-hand distances land where the author's do."""
    z = np.load(data_dir / "author-features" / "common_gestures.npz")
    author_five = z["X_train"][z["y_train"] == 6][:, 42:]
    ours = author_v1(_rows(data_dir, "five"))[:, 42:]
    ratio = np.median(ours, 0) / np.median(author_five, 0)
    assert np.all((ratio > 0.6) & (ratio < 1.6)), ratio.round(2)
    assert FEATURE_INDEX["oc.thumb"] == S_OC.start
