"""The synthetic hand shows every shipped pose and gesture, with seeded human variability."""

import numpy as np
import pytest

from gesturefsm.errors import ConfigError
from gesturefsm.hand.features import S_OC
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.poses import POSE_NAMES
from gesturefsm.hand.scripts import load_script
from gesturefsm.hand.synthetic import DYNAMIC_NAMES, SyntheticHand, Variability

OPEN = np.array([0.94, 0.8, 0.8, 0.8, 0.8])
CLOSED = np.array([0.85, 0.6, 0.6, 0.6, 0.6])
# open (1) / closed (0) / either (None) per finger, thumb first, as the thesis's rules read them
EXPECTED = {
    "open_hand": (1, 1, 1, 1, 1),
    "five": (1, 1, 1, 1, 1),
    "grab": (0, 0, 0, 0, 0),
    "point": (None, 1, 0, 0, 0),
    "one": (None, 1, 0, 0, 0),
    "victory": (None, 1, 1, 0, 0),
    "two": (None, 1, 1, 0, 0),
    "three": (1, 1, 1, 0, 0),
    "four": (0, 1, 1, 1, 1),
    "rock": (None, 1, 0, 0, 1),
    "respectful": (0, 1, 1, 1, 0),
    "spock": (None, 1, 1, 1, 1),
    "pinch": (None, None, 1, 1, 1),
    "thumbs_up": (1, 0, 0, 0, 0),
    "italian": (None,) * 5,
}


def _held(pose, seed, **var):
    src = SyntheticHand([{"pose": pose, "hold": 0.6}], Variability(seed=seed, **var))
    side = var.get("side", "right")
    return [s.processed[side] for s in HandPipeline().run(src) if s.frame.label == pose and side in s.processed]


@pytest.mark.parametrize("pose", POSE_NAMES)
def test_each_pose_opens_and_closes_the_right_fingers(pose):
    assert set(EXPECTED) == set(POSE_NAMES)
    rows = np.array([pf.values[S_OC] for seed in range(4) for pf in _held(pose, seed)])
    assert len(rows) > 150
    for f, want in enumerate(EXPECTED[pose]):
        if want == 1:
            assert (rows[:, f] > OPEN[f]).mean() >= 0.98, (pose, f)
        elif want == 0:
            assert (rows[:, f] < CLOSED[f]).mean() >= 0.98, (pose, f)


def test_touching_poses_touch():
    for seed in range(3):
        pinch = _held("pinch", seed)
        assert np.median([pf["dist.thumb_index"] for pf in pinch]) < 0.012
        italian = _held("italian", seed)
        assert (
            max(
                np.median([pf[k] for pf in italian])
                for k in ("dist.thumb_index", "dist.index_middle", "dist.middle_ring", "dist.ring_pinky")
            )
            < 0.03
        )
    spock = _held("spock", 0)
    assert np.median([pf["dist.middle_ring"] for pf in spock]) > 2 * np.median(
        [pf["dist.index_middle"] for pf in spock]
    )


def test_same_seed_same_performance_other_seed_other_person():
    a = [f.hands[0].joints for f in SyntheticHand(variability=Variability(seed=7)) if f.hands][:300]
    b = [f.hands[0].joints for f in SyntheticHand(variability=Variability(seed=7)) if f.hands][:300]
    c = [f.hands[0].joints for f in SyntheticHand(variability=Variability(seed=8)) if f.hands][:300]
    np.testing.assert_array_equal(np.array(a), np.array(b))
    assert not np.allclose(np.array(a), np.array(c))


def test_sensor_like_timing_drops_and_confidence_dips():
    frames = list(SyntheticHand(variability=Variability(seed=1, drop_prob=0.01, dip_prob=0.01)))
    t = np.array([f.timestamp for f in frames])
    dt = np.diff(t)
    assert 0.009 < np.median(dt) < 0.011 and dt.std() > 0.0005  # ~100 Hz with jitter
    assert np.sum(dt > 0.015) > 10  # dropped frames leave gaps
    conf = np.array([f.hands[0].confidence for f in frames if f.hands])
    assert 0.01 < np.mean(conf < 0.4) < 0.2
    ids = np.diff([f.id for f in frames])
    assert (ids >= 1).all()


def test_dynamic_gestures_move_as_named():
    def palm(name):
        src = SyntheticHand([{"gesture": name}], Variability.perfect())
        return np.array([f.hands[0].palm_position for f in src if f.label == name])

    for name, axis, sign in [
        ("swipe_left", 0, -1),
        ("swipe_right", 0, 1),
        ("swipe_up", 1, 1),
        ("swipe_down", 1, -1),
        ("swipe_forward", 2, -1),
        ("swipe_back", 2, 1),
    ]:
        p = palm(name)
        assert sign * (p[-1, axis] - p[0, axis]) > 0.15, name
    tip = [
        f.hands[0].joints[1, 4, 1]
        for f in SyntheticHand([{"gesture": "pin"}], Variability.perfect())
        if f.label == "pin"
    ]
    assert max(tip) - min(tip) > 0.02  # the index tip dips; the palm stays
    c = palm("circle_cw")
    ang = np.unwrap(np.arctan2(c[:, 1] - c[:, 1].mean(), c[:, 0] - c[:, 0].mean()))
    assert ang[-1] - ang[0] < -5  # clockwise as the user sees it
    assert set(DYNAMIC_NAMES) >= {"touch", "pin", "circle_ccw"}


def test_left_hand_mirrors_the_right():
    right = _held("point", 0, side="right")[0]
    left = _held("point", 0, side="left")[0]
    assert left.side == "left"
    np.testing.assert_allclose(left.values[S_OC], right.values[S_OC], atol=0.05)


def test_script_errors_name_file_and_line(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("- {pose: grab, hold: 1}\n- {pose: fist}\n")
    steps, var = load_script(path)
    with pytest.raises(ConfigError) as e:
        SyntheticHand(steps, Variability(**var), str(path))
    assert str(e.value).startswith(f"{path}:2: unknown pose 'fist'")
    path.write_text("- {pose: grab, hold: -1}\n")
    with pytest.raises(ConfigError, match=r"s.yaml:1: hold must be a non-negative number, got -1"):
        SyntheticHand(load_script(path)[0], name=str(path))
    path.write_text("- {gesture: swipe_left, hold: 2}\n")
    with pytest.raises(
        ConfigError,
        match=r"s.yaml:1: gesture step: unknown field 'hold' \(allowed: gesture, still, "
        r"distance\)",
    ):
        SyntheticHand(load_script(path)[0], name=str(path))
    path.write_text("- {pose: grab,\n   hlod: 2}\n")  # misspelt: its own line, and what was meant
    with pytest.raises(ConfigError, match=r"s.yaml:2: pose step: unknown field 'hlod'; did you mean 'hold'\?"):
        SyntheticHand(load_script(path)[0], name=str(path))
    path.write_text("steps:\n  - {pose: grab}\nvariability: {sead: 3}\n")
    with pytest.raises(ConfigError, match=r"s.yaml:3: unknown variability field 'sead'"):
        load_script(path)
    path.write_text("- {pose: grab\n")
    with pytest.raises(ConfigError, match=r"s.yaml:2: not valid YAML"):
        load_script(path)
