"""Dynamic gestures learned from demonstrations: DTW, ProMP, models on disk, real users, a live stream."""

import json

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.synthetic import SyntheticHand, Variability, mixed_script
from gesturefsm.recognize.dynamic import dtw
from gesturefsm.recognize.dynamic import formats as dynamicformats
from gesturefsm.recognize.dynamic import model as dynamicmodel
from gesturefsm.recognize.dynamic.data import synthetic_dynamic
from gesturefsm.recognize.dynamic.promp import ProMPSet
from gesturefsm.recognize.dynamic.spotter import DynamicSpotter
from gesturefsm.recognize.dynamic.streameval import gesture_spans, score_stream
from gesturefsm.recognize.dynamic.trajectory import Track, TrajectorySpec


def textbook_dtw(a, b, w):
    """Listing 3.1 with a Sakoe-Chiba band, one cell at a time."""
    n = len(a)
    d = np.full((n + 1, n + 1), np.inf)
    d[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(max(1, i - w), min(n, i + w) + 1):
            d[i, j] = np.linalg.norm(a[i - 1] - b[j - 1]) + min(d[i - 1, j - 1], d[i - 1, j], d[i, j - 1])
    return d[n, n]


@pytest.mark.parametrize("band, w", [(0.1, 3), (0.3, 9), (None, 29)])
def test_c_and_vectorised_dtw_equal_the_textbook_and_the_bound_holds(band, w):
    rng = np.random.default_rng(0)
    q = rng.normal(size=(30, 4)).cumsum(0)
    templates = rng.normal(size=(6, 30, 4)).cumsum(1)
    textbook = [textbook_dtw(q, t, w) for t in templates]
    np.testing.assert_allclose(dtw.dtw_reference(q, templates, band), textbook, rtol=1e-12)
    d = dtw.dtw_many(q, templates, band)
    np.testing.assert_allclose(d, textbook, rtol=1e-12)
    assert (dtw.lb_keogh(q, templates, band) <= d + 1e-9).all()


def test_pruned_nearest_neighbours_are_the_exact_ones():
    rng = np.random.default_rng(1)
    centres = rng.normal(size=(5, 40, 3)).cumsum(1)
    templates = centres[rng.integers(0, 5, 120)] + rng.normal(0, 0.3, (120, 40, 3))
    q = centres[2] + rng.normal(0, 0.3, (40, 3))
    idx, d, runs = dtw.nearest(q, templates, k=5)
    full = dtw.dtw_many(q, templates)
    np.testing.assert_allclose(d, np.sort(full)[:5])
    assert runs < len(templates)  # the lower bound spared some


def test_promp_learns_a_gesture_and_conditions_on_a_via_point():
    rng = np.random.default_rng(2)
    z = np.linspace(0, 1, 100)
    up = np.array([np.stack([np.sin(np.pi * z) * a, z * b], 1) for a, b in rng.normal(1, 0.1, (20, 2))])
    down = np.array([np.stack([-np.sin(np.pi * z) * a, z * b], 1) for a, b in rng.normal(1, 0.1, (20, 2))])
    ps = ProMPSet.fit(np.vstack([up, down]), ["up"] * 20 + ["down"] * 20, k=12, pool=0.0)
    mean_up = ps.mean_trajectories()[ps.classes.index("up")]
    assert np.abs(mean_up - up.mean(0)).max() < 0.05
    ll = ps.log_likelihood(np.stack([up[0], down[0]]))
    assert ps.classes[ll[0].argmax()] == "up" and ps.classes[ll[1].argmax()] == "down"
    p = ps.promps[ps.classes.index("up")].condition(ps.psi, 50, np.array([1.3, 0.5]))
    np.testing.assert_allclose(p.mean_trajectory(ps.psi)[50], [1.3, 0.5], atol=0.02)
    samples = ps.promps[0].sample(ps.psi, 5, rng)
    assert samples.shape == (5, 100, 2)


def test_trajectory_spec_refuses_what_it_cannot_compute():
    with pytest.raises(ConfigError, match="unknown trajectory channel 'plam'; did you mean 'palm'"):
        TrajectorySpec(channels={"plam": 1.0})
    with pytest.raises(ConfigError, match="scale must be one of fixed, minmax, extent"):
        TrajectorySpec(scale="unit")
    with pytest.raises(ConfigError, match="at least 4 frames with a hand"):
        Track.from_hands([0.0, 0.01], [])


@pytest.fixture(scope="module")
def synthetic_model():
    data = synthetic_dynamic(users=3, reps=2)
    assert not data.skipped
    return dynamicmodel.train(data.tracks, data.labels, data.users)


def test_model_round_trips_and_refuses_a_tampered_file(tmp_path, synthetic_model):
    out = dynamicmodel.save(synthetic_model, tmp_path / "m")
    back = dynamicformats.load(out)
    data = synthetic_dynamic(users=1, reps=1, seed=9)
    a, b = synthetic_model.predict(data.tracks), back.predict(data.tracks)
    np.testing.assert_allclose(a.probs, b.probs)
    assert a.labels == b.labels
    card = json.loads((out / "card.json").read_text())
    assert card["format"] == "gesturefsm-dynamic-model" and card["options"]["method"] == "knn"
    w = out / "weights.safetensors"
    w.write_bytes(w.read_bytes()[:-8] + b"\0" * 8)
    with pytest.raises(ConfigError, match="weights.safetensors does not match the card's weights_sha256"):
        dynamicformats.load(out)


def test_spotter_finds_gestures_in_ordinary_motion_and_nothing_else(synthetic_model):
    frames = list(SyntheticHand(mixed_script(3, gestures=8), Variability(seed=4321)))
    spotter = DynamicSpotter(synthetic_model)
    found = []
    for st in HandPipeline().run(frames):
        pf = st.processed.get("right")
        d = spotter.update(st.frame.timestamp, pf.hand if pf is not None else None)
        if d is not None:
            found.append(d)
    minutes = (frames[-1].timestamp - frames[0].timestamp) / 60
    sc = score_stream(gesture_spans(frames, synthetic_model.classes), found, minutes)
    assert sc.detected >= 7 and len(sc.false) <= 1, (sc.missed, sc.false)
    assert any(d.gesture == "unknown" for d in spotter.log)  # ordinary motion was judged and refused
    assert all(0 < lat < 1.5 for lat in sc.onset_latency_s)


def test_train_on_two_real_users_and_recognise_the_third_floor_88pct_under_todays_90pct(tmp_path, data_dir, capsys):
    out = tmp_path / "dyn"
    assert (
        main(
            [
                "train",
                "dynamic",
                "--data",
                str(data_dir / "guinevere"),
                "--exclude-users",
                "03",
                "--out",
                str(out),
                "--json",
            ]
        )
        == 0
    )
    trained = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert trained["samples"] == 184 and len(trained["classes"]) == 17
    assert main(["eval", "--model", str(out), "--data", str(data_dir / "guinevere"), "--users", "03", "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["accuracy_top"] >= 0.88  # 90.2% measured; the plain palm path gets 47%
    assert report["accuracy_judged"] >= report["accuracy_top"]
    # the speed is bench/dtw.py's to measure (a loaded machine is slow, not wrong)
    assert report["ms_per_query"] > 0 and report["templates"] == 184


def test_eval_names_labels_the_model_does_not_know(tmp_path, data_dir, capsys):
    one = tmp_path / "drop.yaml"
    one.write_text("".join(f"{g}: none\n" for g in ("tap", "thumbs_up")))
    main(
        [
            "train",
            "dynamic",
            "--data",
            str(data_dir / "guinevere"),
            "--users",
            "01",
            "--labels",
            str(one),
            "--out",
            str(tmp_path / "no_tap"),
        ]
    )
    capsys.readouterr()
    assert (
        main(["eval", "--model", str(tmp_path / "no_tap"), "--data", str(data_dir / "guinevere"), "--users", "02"]) == 2
    )
    err = capsys.readouterr().err
    assert "--labels: labels tap, thumbs_up are not gestures of the model; map them with a label map" in err


def _button_scenario(tmp_path, model_dir):
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    src = (root / "examples" / "button.yaml").read_text()
    src = src.replace("../scenes", str(root / "scenes")).replace("../behaviours", str(root / "behaviours"))
    src = src.replace("operator:", f"recognizer: {{dynamic: {model_dir}}}\noperator:")
    path = tmp_path / "button_dynamic.yaml"
    path.write_text(src)
    return path


def test_a_learned_pin_clicks_the_button_and_without_pin_nothing_clicks(tmp_path, synthetic_model):
    from gesturefsm.hand.synthetic import DYNAMIC_NAMES
    from gesturefsm.runs.runner import run
    from gesturefsm.scenario.spec import load_scenario

    dynamicmodel.save(synthetic_model, tmp_path / "with_pin")
    result = run(load_scenario(_button_scenario(tmp_path, tmp_path / "with_pin")))
    assert result.success, result.criteria
    no_pin = synthetic_dynamic(users=3, reps=2, names=tuple(n for n in DYNAMIC_NAMES if n != "pin"))
    dynamicmodel.save(dynamicmodel.train(no_pin.tracks, no_pin.labels, no_pin.users), tmp_path / "no_pin")
    result = run(load_scenario(_button_scenario(tmp_path, tmp_path / "no_pin")))
    clicks = {o.criterion: o.ok for o in result.criteria}
    assert not clicks["clicks(button=button_2, count=1)"]  # the rules' pin detector is not there
    assert clicks["clicks(button=button_1, count=0)"] and clicks["no_collision"]


def test_scenario_refuses_a_dynamic_model_with_gestures_the_behaviour_lacks(tmp_path):
    from gesturefsm.scenario.spec import load_scenario

    data = synthetic_dynamic(users=2, reps=1, names=("swipe_left", "swipe_right"))
    m = dynamicmodel.train(data.tracks, ["wave" if l == "swipe_left" else l for l in data.labels], data.users)
    dynamicmodel.save(m, tmp_path / "wave")
    path = _button_scenario(tmp_path, tmp_path / "wave")
    with pytest.raises(ConfigError, match="the model's gestures wave are not in the gesture file"):
        load_scenario(path)


def test_calibrated_probabilities_keep_the_nearest_class_on_top(synthetic_model):
    rng = np.random.default_rng(5)
    bad = rng.uniform(1, 2, (200, len(synthetic_model.classes)))
    p = synthetic_model.probabilities(bad)
    np.testing.assert_allclose(p.sum(1), 1.0)
    assert (p.argmax(1) == bad.argmin(1)).all()


def test_check_validates_model_folders(tmp_path, synthetic_model, capsys):
    out = dynamicmodel.save(synthetic_model, tmp_path / "dyn")
    assert main(["check", str(out)]) == 0
    assert f"{out}: ok (dynamic model)" in capsys.readouterr().out
    (out / "card.json").write_text("{")
    assert main(["check", str(out)]) == 2
    assert f"{out / 'card.json'}:1: card.json is not valid JSON" in capsys.readouterr().err
    assert main(["check", str(tmp_path)]) == 2  # a folder above it: the model inside is found
    assert f"{out / 'card.json'}:1: card.json is not valid JSON" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["check", str(empty)]) == 2
    assert f"{empty}: no YAML files or model folders under it" in capsys.readouterr().err


def test_vote_and_derivative_options_are_checked_and_the_derivative_rides_in_the_card():
    with pytest.raises(
        ConfigError, match="vote: must be one of mean, harmonic, got 'harmonik'; did you mean 'harmonic'"
    ):
        dynamicmodel.Options(vote="harmonik")
    with pytest.raises(ConfigError, match="derivative weight must be a number >= 0, got -1"):
        TrajectorySpec(derivative=-1.0)
    spec = TrajectorySpec(derivative=0.05)
    assert spec.width == 2 * TrajectorySpec().width  # the series and its rate of change
    assert TrajectorySpec.from_dict(spec.as_dict()) == spec
    old = {k: v for k, v in TrajectorySpec().as_dict().items() if k != "derivative"}
    assert TrajectorySpec.from_dict(old).derivative == 0.0  # a card from before the option
    track = synthetic_dynamic(users=1, reps=1, names=("pin",)).tracks[0]
    s = spec.series(track)
    np.testing.assert_allclose(s[:, : s.shape[1] // 2], TrajectorySpec().series(track))  # the series itself first
    np.testing.assert_allclose(s[:, s.shape[1] // 2 :], np.gradient(s[:, : s.shape[1] // 2], axis=0) * 99 * 0.05)
