"""Every real recording in ../shared/data loads, and the pipeline survives it."""

import numpy as np

from gesturefsm.hand.dataset import scan
from gesturefsm.hand.leapjs import load_leapjs
from gesturefsm.hand.pipeline import HandPipeline


def test_every_guinevere_file_loads_and_yields_right_hands(data_dir):
    files = scan(data_dir / "guinevere")
    assert len(files) >= 250
    assert {f.user for f in files} == {"01", "02", "03"}
    assert len({f.label for f in files}) == 17
    total = right = 0
    for f in files:
        frames, header = load_leapjs(f.path)
        assert not header["static"] and 30 <= header["rate_hz"] <= 130
        pipe = HandPipeline()
        for step in pipe.run(frames):
            total += 1
            right += "right" in step.processed
        stats = pipe.stats()
        assert stats["frames_in"] == len(frames)
    assert right / total > 0.9  # the spurious left hands and empty frames are the rest


def test_every_mmhgr_file_loads_as_independent_frames_without_wrist_or_carp(data_dir):
    files = scan(data_dir / "mmhgr")
    assert len(files) >= 280  # 16 poses x 18 users, a few recordings missing in the source
    for f in files:
        frames, header = load_leapjs(f.path)
        assert header["static"] and all(fr.independent for fr in frames)
        for fr in frames:
            for h in fr.hands:
                assert np.isnan(h.wrist).all() and np.isnan(h.joints[:, 0]).all()
                assert np.isfinite(h.joints[:, 1:]).all()


def test_spurious_second_hands_are_resolved_to_one_per_side(data_dir):
    frames, _ = load_leapjs(data_dir / "guinevere" / "01" / "C_swipe_down-1.json")
    assert any(len(f.hands) > 1 for f in frames)
    pipe = HandPipeline()
    for step in pipe.run(frames):
        assert set(step.processed) <= {"left", "right"}
        if "right" in step.processed:
            rights = [h for h in step.frame.hands if h.side == "right"]
            assert step.processed["right"].hand_id == max(rights, key=lambda h: h.confidence).id
