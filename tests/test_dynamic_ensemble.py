"""The DTW + landmark-network ensemble: trained by the CLI on a few real guinevere gestures, saved and
loaded, refused when its members or landmark set do not fit, judged through eval and the spotter."""

import json
import shutil

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError
from gesturefsm.recognize import modelcard
from gesturefsm.recognize.dynamic import ensemble
from gesturefsm.recognize.dynamic import formats as dynamicformats
from gesturefsm.recognize.dynamic import model as dynamicmodel
from gesturefsm.recognize.dynamic import net as dynamicnet
from conftest import made_once

# gestures that move alike and differ in the hand (the net's confusions) or in the fingers (DTW's)
GESTURES = ("swipe_up", "C_swipe_up", "open_hand_up", "thumbs_up", "thumbs_down", "tap")


def _subset(data_dir, root):
    """A guinevere-layout folder with only GESTURES' recordings (links to the shared files): 4 of each
    a user (swipe_up: 12)."""
    for user in ("01", "02", "03"):
        (root / user).mkdir(parents=True)
        for f in sorted((data_dir / "guinevere" / user).glob("*.json")):
            if f.name.split("-")[0].split("#")[0] in GESTURES:
                (root / user / f.name).symlink_to(f.resolve())
    return root


@pytest.fixture(scope="module")
def trained(data_dir, tmp_path_factory):
    """An ensemble trained on users 01 and 02 (the weight chosen by leave-one-user-out over them), and
    the data folder (user 03 never trained on): made once for the run and shared by every pytest-xdist
    worker (tests copy the folder before they change it), so this module's tests spread."""
    tmp = made_once(tmp_path_factory, "ensemble", lambda tmp: _train(data_dir, tmp))
    return tmp / "e", tmp / "guin"


def _train(data_dir, tmp):
    data = _subset(data_dir, tmp / "guin")
    out = tmp / "e"
    # one network in the net member (--members 1) of 20 epochs: the combination is under test, not the
    # net's size; 20 epochs still give a net the held-out weight mixes in (0.45), where 10 leave it out
    args = [
        "train",
        "dynamic",
        "--method",
        "ensemble",
        "--pose",
        "--epochs",
        "20",
        "--members",
        "1",
        "--data",
        str(data),
    ]
    assert main([*args, "--exclude-users", "03", "--out", str(out), "--json"]) == 0


def test_the_ensemble_saves_safetensors_and_a_card_and_loads_the_same_model(trained, tmp_path, capsys):
    out, data = trained
    files = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    assert files == [
        "card.json",
        "member_0/card.json",
        "member_0/weights.safetensors",
        "member_1/card.json",
        "member_1/weights.safetensors",
        "weights.safetensors",
    ]
    card = json.loads((out / "card.json").read_text())
    assert card["format"] == "gesturefsm-dynamic-ensemble" and card["landmarks"]["set"] == "hand21"
    assert [m["method"] for m in card["members"]] == ["knn", "net"]
    cal = card["training"]["calibration"]
    assert cal["heldout_queries"] > 0 and set(cal["table"]) == {f"{w:.2f}" for w in ensemble.WEIGHT_GRID}
    w = card["options"]["weights"]
    assert w[0] == cal["weight"] and abs(sum(w) - 1) < 1e-9
    model = dynamicformats.load(out)  # through the loader every dynamic model goes through
    assert isinstance(model, ensemble.EnsembleModel) and model.classes == sorted(GESTURES)
    assert isinstance(model.members[0], dynamicmodel.DynamicModel)
    assert isinstance(model.members[1], dynamicnet.NetModel)
    from gesturefsm.hand.dataset import scan
    from gesturefsm.recognize.dynamic.data import load_dynamic

    test = load_dynamic([f for f in scan(data) if f.user == "03"][::3])
    p = model.predict(test.tracks)
    # the combination is the documented one: the members' floored log-probabilities, weighted, softmax at T
    parts = [m.predict(test.tracks).probs for m in model.members]
    z = ensemble.combine(parts, model.opts.weights, model.opts.floor, model.opts.temperature)
    np.testing.assert_allclose(p.probs, ensemble.softmax(z), rtol=1e-6, atol=1e-9)
    again = ensemble.save(model, tmp_path / "copy")
    back = dynamicformats.load(again)
    np.testing.assert_allclose(back.predict(test.tracks).probs, p.probs, rtol=1e-6, atol=1e-9)
    assert main(["check", str(out)]) == 0
    assert f"{out}: ok (dynamic model)" in capsys.readouterr().out


def _copy(out, tmp_path, name):
    dst = tmp_path / name
    shutil.copytree(out, dst)
    return dst


def _reseal(path, edit):
    card = json.loads(path.read_text())
    edit(card)
    path.write_text(json.dumps(modelcard.seal(card)))  # resealed: the ensemble's own check must refuse it


def test_the_card_refuses_a_mismatched_member_or_landmark_set(trained, tmp_path, data_dir):
    out, _ = trained
    # a member edited since the ensemble was saved (its own card resealed, so it loads alone)
    bad = _copy(out, tmp_path, "edited")
    _reseal(bad / "member_1" / "card.json", lambda c: c.update(temperature=c["temperature"] * 2))
    dynamicformats.load(bad / "member_1")
    with pytest.raises(ConfigError) as e:
        dynamicformats.load(bad)
    assert str(e.value) == (
        f"{bad / 'card.json'}: member member_1: its card.json changed since the ensemble was saved "
        "(card_sha256 differs): the members must be the ones the weights were chosen for; train the ensemble again"
    )
    # members of other gestures than the ensemble's card names
    bad = _copy(out, tmp_path, "classes")
    _reseal(bad / "card.json", lambda c: c.update(classes=[*c["classes"][1:], c["classes"][0]]))
    with pytest.raises(ConfigError, match=r"card.json: member member_0 knows the gestures C_swipe_up, open_hand_up"):
        dynamicformats.load(bad)
    # a landmark set this code does not make
    bad = _copy(out, tmp_path, "landmarks")
    _reseal(bad / "card.json", lambda c: c["landmarks"].update(set="mediapipe33", names=["nose"] * 33))
    with pytest.raises(ConfigError) as e:
        dynamicformats.load(bad)
    assert str(e.value) == (
        f"{bad / 'card.json'}: card.json: made for landmark set 'mediapipe33' version 1, but this code makes "
        "'hand21' version 1 (21 points); retrain the ensemble"
    )
    # a member of the wrong landmark set is the net's own refusal, named as the member
    bad = _copy(out, tmp_path, "member_landmarks")
    _reseal(bad / "member_1" / "card.json", lambda c: c["landmarks"].update(set="mediapipe33"))
    _reseal(
        bad / "card.json",
        lambda c: c["members"][1].update(
            card_sha256=json.loads((bad / "member_1" / "card.json").read_text())["card_sha256"]
        ),
    )
    with pytest.raises(ConfigError, match=r"member member_1: .*trained on landmark set 'mediapipe33'"):
        dynamicformats.load(bad)


def test_eval_judges_it_on_a_user_never_trained_on_at_least_as_well_as_its_weaker_member(trained, tmp_path, capsys):
    out, data = trained
    capsys.readouterr()
    scores = {}
    for name, d in (("ensemble", out), ("knn", out / "member_0"), ("net", out / "member_1")):
        # each member alone is a model folder of its own, as trained for the ensemble
        assert main(["eval", "--model", str(d), "--data", str(data), "--users", "03", "--json"]) == 0
        scores[name] = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    e = scores["ensemble"]
    assert e["method"] == "ensemble" and e["ms_per_query"] > 0 and "templates" not in e
    # measured: ensemble 75.0% (kNN weight 0.45), kNN 90.6%, net 75.0% of user 03's 32 recordings
    assert e["accuracy_top"] >= min(scores["knn"]["accuracy_top"], scores["net"]["accuracy_top"])
    assert e["accuracy_top"] > 2 / len(GESTURES)  # chance is 1/6


def test_the_spotter_cuts_gestures_out_of_a_stream_and_the_ensemble_names_them(trained):
    """User 03's recordings played one after another, the hand held still before and after each and out
    of view between them: the motion segmenter cuts them out, the ensemble names them."""
    from gesturefsm.hand.dataset import scan
    from gesturefsm.hand.recording import load_any
    from gesturefsm.hand.pipeline import HandPipeline
    from gesturefsm.recognize.dynamic.spotter import DynamicSpotter

    out, data = trained
    model = dynamicformats.load(out)
    spotter = DynamicSpotter(model)
    files = [f for f in scan(data) if f.user == "03" and f.label in ("swipe_up", "tap", "thumbs_down")][::2]
    t, spans = 0.0, []
    for f in files:
        steps = list(HandPipeline().run(load_any(f.path)[0]))
        seen = [side for s in steps for side in s.processed]
        side = max(("right", "left"), key=seen.count)  # the side seen most, as the dataset reader takes it
        hands = [s.processed[side].hand for s in steps if side in s.processed]
        ts = np.array([s.processed[side].t for s in steps if side in s.processed])
        dt = float(np.median(np.diff(ts)))
        for _ in range(20):
            t += dt
            spotter.update(t, None)
        start = t
        for h in [hands[0]] * 30 + hands + [hands[-1]] * 30:
            t += dt
            spotter.update(t, h)
        spans.append((start, t, f.label))
    judged = {}
    for d in spotter.log:
        mid = (d.start + d.end) / 2
        k = next(i for i, (a, b, _) in enumerate(spans) if a <= mid <= b)
        judged.setdefault(k, d.gesture)
    assert len(judged) >= 0.75 * len(files), spotter.log
    named = [k for k in judged if judged[k] != "unknown"]
    assert named and sum(judged[k] == spans[k][2] for k in named) / len(named) > 0.5, (judged, spans)


def test_weight_is_the_ensembles_option_and_a_share(tmp_path, capsys):
    base = ["train", "dynamic", "--data", str(tmp_path), "--out", str(tmp_path / "e")]
    assert main([*base, "--method", "knn", "--weight", "0.5"]) == 2
    assert "--weight: --weight is the ensemble's (train dynamic --method ensemble)" in capsys.readouterr().err
    assert main([*base, "--method", "ensemble", "--weight", "1.5"]) == 2
    assert "--weight: must be within [0, 1] (the kNN member's share), got 1.5" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="weight: an ensemble needs a weight in"):
        ensemble.EnsembleOptions(weights=[0.7, 0.7])
