"""pose_hand: the learned models' feature set that does not see which way the palm faces.

mmhgr recorded its fists palm sideways and the tasks hold them palm down; a model
on these features reads a fist as a fist either way.
"""

import numpy as np
from scipy.spatial.transform import Rotation

from gesturefsm.hand.features import compute_features
from gesturefsm.hand.frame import Hand
from gesturefsm.hand.synthetic import SyntheticHand, Variability
from gesturefsm.recognize.static.poseset import POSE_SETS, pose_features


def a_fist() -> Hand:
    frames = [f for f in SyntheticHand([{"pose": "grab", "hold": 0.3}], Variability.perfect()) if f.label == "grab"]
    return frames[-1].hands[0]


def turned(h: Hand, rot: Rotation) -> Hand:
    """The same hand, turned about its palm centre (and moved, as a pose is a pose anywhere)."""
    r = rot.as_matrix()
    p = h.palm_position + np.array([0.05, 0.02, -0.03])
    return Hand(
        h.id,
        h.side,
        h.confidence,
        p,
        r @ h.palm_normal,
        r @ h.palm_direction,
        (h.joints - h.palm_position) @ r.T + p,
        wrist=(h.wrist - h.palm_position) @ r.T + p,
    )


def row(h: Hand) -> np.ndarray:
    return compute_features(h, np.zeros(3), np.zeros(3))


def test_a_fist_turned_palm_sideways_has_the_same_pose_hand_features():
    fist = a_fist()
    sideways = turned(fist, Rotation.from_euler("xyz", [10, 35, 90], degrees=True))
    a, b = pose_features(row(fist), "pose_hand"), pose_features(row(sideways), "pose_hand")
    assert a.shape == (1, len(POSE_SETS.get("pose_hand").names)) == (1, 80)
    np.testing.assert_allclose(a, b, atol=1e-9)
    # the default set sees the palm's orientation (mmhgr's palm / palm_u differ only in it)
    assert np.abs(pose_features(row(fist)) - pose_features(row(sideways))).max() > 0.5


def test_pose_hand_is_a_registered_feature_set_train_static_can_name():
    assert "pose_hand" in POSE_SETS.names()
    assert all(not n.startswith(("normal.", "direction.", "ed.")) for n in POSE_SETS.get("pose_hand").names)
