"""The ring buffer stays bounded and ordered; One Euro smooths a still hand without lagging a moving one."""

import numpy as np
import pytest

from gesturefsm.errors import ConfigError
from gesturefsm.hand.buffer import RingBuffer
from gesturefsm.hand.features import N_FEATURES, ProcessedFrame
from gesturefsm.hand.filters import OneEuro, OneEuroConfig
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.synthetic import SyntheticHand, Variability


def _pf(t):
    return ProcessedFrame(t, "right", 1, np.full(N_FEATURES, t))


def test_ring_buffer_keeps_the_newest_frames_in_order():
    buf = RingBuffer(capacity=5)
    for i in range(12):
        buf.append(_pf(float(i)))
    t, v = buf.last()
    assert len(buf) == 5 and t.tolist() == [7, 8, 9, 10, 11]
    assert v[:, 0].tolist() == [7, 8, 9, 10, 11]
    assert buf.last(2)[0].tolist() == [10, 11]
    assert buf.window(2.5)[0].tolist() == [9, 10, 11]
    assert buf.feature("oc.index", 3).tolist() == [9, 10, 11]
    assert buf.latest()[0] == 11


def test_pipeline_memory_is_bounded_at_300_frames_by_default():
    pipe = HandPipeline()
    for _ in pipe.run(SyntheticHand([{"pose": "grab", "hold": 5.0}], Variability(seed=2))):
        pass
    assert len(pipe.memory["right"]) == 300 and len(pipe.memory["left"]) == 0


def test_one_euro_reduces_jitter_of_a_still_hand_and_follows_a_swipe():
    noisy = SyntheticHand(
        [{"pose": "open_hand", "hold": 2.0}, {"gesture": "swipe_right"}],
        Variability(seed=3, noise_m=0.003, drop_prob=0.0),
    )
    raw = HandPipeline()
    filt = HandPipeline(filter_factory=OneEuroConfig.parse("one-euro:min_cutoff=1,beta=5").factory())
    frames = list(noisy)
    a = np.array([s.processed["right"]["tip.index.x"] for s in raw.run(frames) if s.processed])
    b = np.array([s.processed["right"]["tip.index.x"] for s in filt.run(frames) if s.processed])
    still = slice(50, 200)
    assert np.std(np.diff(b[still])) < 0.5 * np.std(np.diff(a[still]))
    assert abs(b[-1] - a[-1]) < 0.01  # no lasting lag after the swipe


def test_one_euro_config_errors():
    with pytest.raises(ConfigError, match="filter: unknown filter 'kalman'"):
        OneEuroConfig.parse("kalman")
    with pytest.raises(ConfigError, match="one-euro has no parameter 'cutoff'"):
        OneEuroConfig.parse("one-euro:cutoff=1")
    with pytest.raises(ConfigError, match="one-euro beta must be a number"):
        OneEuroConfig.parse("one-euro:beta=fast")
    with pytest.raises(ConfigError, match="min_cutoff and d_cutoff must be > 0"):
        OneEuro(min_cutoff=0)
