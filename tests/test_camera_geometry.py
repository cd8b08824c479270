"""The camera geometry: 21 landmarks <-> our Hand, for both placements and mirrored views.

No MediaPipe here: an ideal detector's landmarks are made from the synthetic hand, so the
mapping back must give the same hand."""

import numpy as np
import pytest

from gesturefsm.errors import ConfigError
from gesturefsm.hand.camera import CameraConfig, Landmarks, hand_to_landmarks, landmarks_to_hand, side_of
from gesturefsm.hand.features import FeatureExtractor
from gesturefsm.hand.frame import Frame
from gesturefsm.hand.synthetic import SyntheticHand, Variability


def _hands(pose="open_hand"):
    steps = [{"pose": pose, "hold": 0.3}, {"move": [0.08, 0.05, 0.05], "duration": 0.5}]
    return [f.hands[0] for f in SyntheticHand(steps, Variability(seed=1)) if f.hands][::10]


def _own_size(hand) -> float:
    return float(np.linalg.norm(hand.joints[2, 1] - hand.wrist))


@pytest.mark.parametrize("placement", ["desk", "above"])
@pytest.mark.parametrize("mirrored", [False, True])
def test_world_landmarks_map_back_to_the_same_hand(placement, mirrored):
    for hand in _hands():
        cfg = CameraConfig(placement=placement, mirrored=mirrored, hand_size_m=_own_size(hand), shape="world")
        back = landmarks_to_hand(hand_to_landmarks(hand, cfg, 640, 360), cfg, 640, 360, hand_id=7)
        assert back.side == hand.side and back.id == 7
        np.testing.assert_allclose(back.joints[:, 1:], hand.joints[:, 1:], atol=1e-9)  # every knuckle to tip
        np.testing.assert_allclose(back.wrist, hand.wrist, atol=1e-9)
        # the metacarpals run from the wrist, the thumb's has zero length at its base
        np.testing.assert_allclose(back.joints[1:, 0], np.tile(hand.wrist, (4, 1)), atol=1e-9)
        np.testing.assert_allclose(back.joints[0, 0], back.joints[0, 1])


def test_the_image_shape_keeps_the_pose_within_a_few_millimetres():
    for hand in _hands():
        cfg = CameraConfig(hand_size_m=_own_size(hand), shape="image")
        back = landmarks_to_hand(hand_to_landmarks(hand, cfg, 640, 360), cfg, 640, 360, 1)
        rel = (back.joints[:, 1:] - back.wrist) - (hand.joints[:, 1:] - hand.wrist)
        assert np.abs(rel).max() < 0.008


def test_a_palm_facing_a_desk_camera_is_a_palm_facing_the_sensor():
    """Features see camera hands as Leap hands: open fingers, the palm normal down."""
    hand = _hands()[0]
    cfg = CameraConfig(hand_size_m=_own_size(hand))
    back = landmarks_to_hand(hand_to_landmarks(hand, cfg, 640, 360), cfg, 640, 360, 1)
    pf = FeatureExtractor().process(Frame(0.0, (back,), 0))["right"]
    assert pf["normal.y"] < -0.6
    assert min(pf[f"oc.{f}"] for f in ("thumb", "index", "middle", "ring", "pinky")) > 0.9


def test_a_hand_smaller_than_declared_reads_further_away():
    hand = _hands()[0]
    true = CameraConfig(hand_size_m=_own_size(hand), shape="world")
    lm = hand_to_landmarks(hand, true, 640, 360)
    wrong = CameraConfig(hand_size_m=_own_size(hand) * 1.2, shape="world")
    back = landmarks_to_hand(lm, wrong, 640, 360, 1)
    # distance from the lens grows with the declared size (depth from apparent size)
    d_true = hand.palm_position[1] - true.box_center[1] + true.distance_m
    d_back = back.palm_position[1] - true.box_center[1] + true.distance_m
    assert d_back == pytest.approx(1.2 * d_true, rel=0.02)


def test_handedness_conventions_of_both_detectors():
    lm = lambda label, mirrored_convention: Landmarks(
        np.zeros((21, 3)), np.zeros((21, 3)), label, 0.9, mirrored_convention
    )
    # the legacy solution names hands as if every image were a selfie view
    assert side_of(lm("Left", True), mirrored=False) == "right"
    assert side_of(lm("Left", True), mirrored=True) == "left"
    # the Tasks API names them as they are in an unmirrored image
    assert side_of(lm("Right", False), mirrored=False) == "right"
    assert side_of(lm("Right", False), mirrored=True) == "left"
    assert side_of(lm("Unknown", False), mirrored=False) == "?"


def test_bad_camera_settings_name_the_field():
    with pytest.raises(ConfigError, match="camera placement 'ceiling' is not one of desk, above"):
        CameraConfig(placement="ceiling")
    with pytest.raises(ConfigError, match="camera hand_size_m must be a number in 0.03..0.3, got nan"):
        CameraConfig(hand_size_m=float("nan"))
    with pytest.raises(ConfigError, match="camera shape 'depth' is not one of image, world"):
        CameraConfig(shape="depth")
