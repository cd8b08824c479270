"""DTW in C (dtaidistance) against the numpy reference: the same distances to 1e-9 and the same
nearest neighbours on real guinevere recordings, the band's edge exactly ours, a missing C
library said once, and fastdtw without its extra."""

import sys

import numpy as np
import pytest

from gesturefsm.errors import OptionError
from gesturefsm.hand.dataset import scan, select_users
from gesturefsm.recognize.dynamic import dtw
from gesturefsm.recognize.dynamic.data import load_dynamic
from gesturefsm.recognize.dynamic.trajectory import TrajectorySpec


@pytest.fixture(scope="module")
def guinevere_series(data_dir):
    """The compared series (every other sample, as the default model compares them) of one user's
    92 recordings (one user keeps the test short; its repetitions are what a kNN compares)."""
    data = load_dynamic(select_users(scan(data_dir / "guinevere"), "01"))
    spec = TrajectorySpec()
    return np.ascontiguousarray(np.array([spec.series(t) for t in data.tracks])[:, ::2])


def test_c_library_is_the_one_running():
    assert dtw.c_library(), "dtaidistance's C extension did not import: DTW would run in numpy"


@pytest.mark.parametrize("band", [0.1, 0.3, None])
def test_c_distances_equal_the_numpy_reference_on_real_recordings(guinevere_series, band):
    series = guinevere_series
    for qi in (0, 37, 71, len(series) - 1):
        others = np.delete(series, qi, 0)
        c = dtw.dtw_many(series[qi], others, band)
        ref = dtw.dtw_reference(series[qi], others, band)
        np.testing.assert_allclose(c, ref, rtol=0, atol=1e-9)
        assert c.min() > 1.0  # real distances, not zeros that would agree anyway


def test_pruned_c_neighbours_are_the_references_nearest_on_real_recordings(guinevere_series):
    series = guinevere_series
    templates = series[::2]  # the first, third, ... repetition of each gesture
    index = dtw.TemplateIndex(templates, 0.1)
    runs = []
    for q in series[1::2][::3]:
        idx, d, r = index.nearest(q, 8)
        ref = dtw.dtw_reference(q, templates, 0.1)
        order = np.argsort(ref, kind="stable")[:8]
        np.testing.assert_array_equal(idx, order)
        np.testing.assert_allclose(d, ref[order], rtol=0, atol=1e-9)
        runs.append(r)
    assert np.mean(runs) < len(templates) / 2  # the projected lower bound spares most of them


def test_projected_lower_bound_never_exceeds_the_distance(guinevere_series):
    series = guinevere_series
    index = dtw.TemplateIndex(series[1:], 0.1, axes=4)
    lb = index.lower_bounds(series[0])
    d = dtw.dtw_reference(series[0], series[1:], 0.1)
    assert (lb <= d + 1e-9).all()
    assert (lb > 0).mean() > 0.9  # and it is a bound that bites


def test_band_edge_is_ours_a_shift_just_inside_is_allowed_and_just_outside_is_not():
    # a random walk and itself shifted: the cheapest path warps exactly as far as the shift
    rng = np.random.default_rng(3)
    walk = rng.normal(size=(80, 3)).cumsum(0)
    q = walk[:50]
    shifted = np.stack([walk[s : s + 50] for s in (4, 5, 6)])  # band 0.1 of 50: |i - j| <= 5
    c = dtw.dtw_many(q, shifted, 0.1)
    np.testing.assert_allclose(c, dtw.dtw_reference(q, shifted, 0.1), rtol=0, atol=1e-9)


def test_a_missing_c_library_is_said_once_and_the_reference_answers(monkeypatch, capsys):
    monkeypatch.setattr(dtw, "_dtw_cc", None)
    monkeypatch.setattr(dtw, "_said_no_c", False)
    rng = np.random.default_rng(4)
    q, templates = rng.normal(size=(20, 3)), rng.normal(size=(5, 20, 3))
    d1 = dtw.dtw_many(q, templates, 0.1)
    idx, d2, _ = dtw.nearest(q, templates, 2, 0.1)
    err = capsys.readouterr().err
    assert err.count("dtaidistance's C library is missing; DTW runs in numpy") == 1
    np.testing.assert_allclose(np.sort(d1)[:2], d2, rtol=0, atol=1e-12)


def test_fastdtw_without_the_thesis_extra_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "fastdtw", None)  # as if the thesis extra were not installed
    rng = np.random.default_rng(5)
    with pytest.raises(OptionError, match=r"distance: fastdtw is not installed: pip install 'gesturefsm\[thesis\]'"):
        dtw.DISTANCES.get("fastdtw")(rng.normal(size=(10, 2)), rng.normal(size=(2, 10, 2)), 0.1)
