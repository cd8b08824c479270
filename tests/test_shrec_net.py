"""The landmark network: trained in seconds on a few SHREC'17 gestures, judged on subjects it never saw."""

import json

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError
from gesturefsm.hand.frame import Hand
from gesturefsm.hand.shrec import hand_of
from gesturefsm.recognize import modelcard, landmarks
from gesturefsm.recognize.dynamic import formats as dynamicformats
from gesturefsm.recognize.dynamic import net as dynamicnet
from conftest import made_once

GESTURES = (1, 7, 9)  # grab, swipe right, swipe up: three classes, chance is 1/3
TRAIN, TEST = (2, 3, 4, 7), (10, 11)  # 69 and 41 sequences of these gestures


def _subset(data_dir, tmp_path, subjects, name):
    """A SHREC-layout folder holding only some subjects' sequences of GESTURES (links to the shared files)."""
    src = data_dir / "shrec17"
    root = tmp_path / name
    root.mkdir()
    for g in GESTURES:
        (root / f"gesture_{g}").symlink_to((src / f"gesture_{g}").resolve())
    lines = [
        l
        for l in (src / "train_gestures.txt").read_text().splitlines()
        if int(l.split()[0]) in GESTURES and int(l.split()[2]) in subjects
    ]
    (root / "train_gestures.txt").write_text("\n".join(lines) + "\n")
    return root


@pytest.fixture(scope="module")
def trained(data_dir, tmp_path_factory):
    """The net trained on the TRAIN subjects, and the TEST subjects' folder: made once for the run
    and shared by every pytest-xdist worker (no test changes the folder), so this module's tests spread."""

    def make(tmp):
        train_dir = _subset(data_dir, tmp, TRAIN, "train")
        _subset(data_dir, tmp, TEST, "test")
        args = ["train", "dynamic", "--data", str(train_dir), "--method", "net", "--epochs", "15"]
        assert main([*args, "--out", str(tmp / "m"), "--json"]) == 0

    tmp = made_once(tmp_path_factory, "shrec-net", make)
    return tmp / "m", tmp / "test"


def test_a_net_trained_in_seconds_beats_chance_on_subjects_it_never_saw(trained, capsys):
    out, test_dir = trained
    card = json.loads((out / "card.json").read_text())
    assert card["format"] == "gesturefsm-dynamic-net" and card["landmarks"]["set"] == "hand21"
    assert card["classes"] == ["grab", "swipe_right", "swipe_up"]
    assert card["training"]["calibration"]["heldout_users"]  # temperature fitted on held-out subjects
    capsys.readouterr()
    assert main(["eval", "--model", str(out), "--data", str(test_dir), "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["method"] == "net" and sum(report["per_class"][c]["support"] for c in card["classes"]) == 41
    assert report["accuracy_top"] > 0.6  # chance: 1/3
    assert report["accuracy"] <= report["accuracy_top"] and report["ms_per_query"] > 0


def test_the_card_refuses_a_mismatched_landmark_set(trained, tmp_path):
    import shutil

    out = shutil.copytree(trained[0], tmp_path / "m")
    card_path = out / "card.json"
    card = json.loads(card_path.read_text())
    card["landmarks"] = {**card["landmarks"], "set": "mediapipe33", "names": ["nose"] * 33}
    card_path.write_text(json.dumps(modelcard.seal(card)))  # resealed: the landmark check itself must refuse it
    with pytest.raises(ConfigError) as e:
        dynamicformats.load(out)
    assert str(e.value) == (
        f"{card_path}: card.json: trained on landmark set 'mediapipe33' version 1, but this "
        "code makes 'hand21' version 1 (21 points); retrain the model"
    )


def test_hand21_is_the_same_set_from_a_leap_hand_and_a_shrec_skeleton(data_dir):
    from gesturefsm.hand.leapjs import load_leapjs

    frames, _ = load_leapjs(next((data_dir / "guinevere" / "01").glob("swipe_left*.json")))
    leap = next(h for f in frames for h in f.hands if h.side == "right")
    skeleton = np.loadtxt(data_dir / "shrec17" / "gesture_1/finger_1/subject_2/essai_1/skeletons_world.txt")
    shrec = hand_of(skeleton[0].reshape(22, 3))
    for hand in (leap, shrec):
        p = landmarks.from_hand(hand)
        assert p.shape == (21, 3) and np.isfinite(p).all()
        np.testing.assert_array_equal(p[0], hand.wrist)
        np.testing.assert_array_equal(p[4], hand.joints[0, 4])  # thumb tip
        np.testing.assert_array_equal(p[9], hand.joints[2, 1])  # middle MCP
        size = np.linalg.norm(p[9] - p[0])
        assert 0.05 < size < 0.12  # metres, the hand-size unit
        loc = landmarks.local(p[None])[0]
        assert abs(np.linalg.norm(loc[9]) - 1.0) < 1e-9 and loc[9, 2] > 0.99  # z runs to the middle knuckle
    assert landmarks.NAMES[:5] == ("wrist", "thumb_cmc", "thumb_mcp", "thumb_ip", "thumb_tip")


def test_a_hand_without_a_wrist_borrows_one_from_its_carp_joints():
    rng = np.random.default_rng(0)
    joints = rng.normal(size=(5, 5, 3))
    hand = Hand(0, "right", 1.0, np.zeros(3), np.array([0, -1.0, 0]), np.array([0, 0, -1.0]), joints)
    p = landmarks.from_hand(hand)  # hand.wrist is NaN
    np.testing.assert_allclose(p[0], joints[1:, 0].mean(0))


def test_augmentation_keeps_a_window_a_window():
    import torch

    t = np.linspace(0, 1, 40)
    p = np.zeros((40, 21, 3))
    p[:, :, 1] = t[:, None]  # every point rises steadily
    dense = torch.as_tensor(dynamicnet.plain(p, t, 64)[None].repeat(8, 0), dtype=torch.float32)
    q = dynamicnet.augmented(dense, 32, torch.Generator().manual_seed(1)).numpy()
    assert q.shape == (8, 32, 21, 3) and np.isfinite(q).all()
    height = q[:, :, :, :].mean(2) @ np.array([0, 1.0, 0])  # rotated a little: y still leads
    assert (np.diff(height, axis=1) > -0.1).all() and (height[:, -1] - height[:, 0] > 0.5).all()


def test_the_net_spots_gestures_in_a_stream_of_skeletons(trained, data_dir):
    """Test subjects' sequences played one after another, the hand held still before and after each
    and out of view between them: the streaming spotter cuts them out and the net names them."""
    from gesturefsm.hand.recording import load_any
    from gesturefsm.recognize.dynamic.spotter import DynamicSpotter, SegmenterConfig

    out, test_dir = trained
    model = dynamicformats.load(out)
    listing = [l.split() for l in (test_dir / "train_gestures.txt").read_text().splitlines()]
    short = [l for l in listing if int(l[6]) <= 90]
    short = [l for g in GESTURES for l in [m for m in short if int(m[0]) == g][:4]]
    cfg = SegmenterConfig(on_speed=0.12, off_speed=0.06, quiet_s=0.15, max_s=3.5)  # 30 fps, slower gestures
    spotter = DynamicSpotter(model, cfg)
    t, spans = 0.0, []
    for g, f, s, e, *_ in short:
        frames, _ = load_any(test_dir / f"gesture_{g}/finger_{f}/subject_{s}/essai_{e}/skeletons_world.txt")
        hands = [frames[0].hands[0]] * 20 + [fr.hands[0] for fr in frames] + [frames[-1].hands[0]] * 20
        for _ in range(10):
            t += 1 / 30
            spotter.update(t, None)
        start = t
        for h in hands:
            t += 1 / 30
            spotter.update(t, h)
        spans.append((start, t, model.classes[GESTURES.index(int(g))]))
    judged = {}
    for d in spotter.log:
        mid = (d.start + d.end) / 2
        k = next(i for i, (a, b, _) in enumerate(spans) if a <= mid <= b)
        judged.setdefault(k, d.gesture)
    assert len(judged) >= 0.75 * len(short), spotter.log  # cut out and judged
    right = sum(judged[k] == spans[k][2] for k in judged)
    assert right / len(judged) > 0.6  # chance: 1/3


def test_a_scenario_takes_the_net_as_its_dynamic_recognizer(trained, tmp_path):
    from pathlib import Path

    from gesturefsm.recognize.dynamic.net import NetModel
    from gesturefsm.scenario.spec import load_scenario

    out, _ = trained
    root = Path(__file__).resolve().parents[1]
    src = (root / "examples" / "button.yaml").read_text()
    src = src.replace("../scenes", str(root / "scenes")).replace("../behaviours", str(root / "behaviours"))
    path = tmp_path / "button_net.yaml"
    path.write_text(src.replace("operator:", f"recognizer: {{dynamic: {out}}}\noperator:"))
    sc = load_scenario(path)  # grab, swipe_right, swipe_up are gestures of the behaviour
    assert Path(sc.dynamic_model) == out and isinstance(dynamicformats.load(sc.dynamic_model), NetModel)


def test_a_live_query_computes_what_the_trained_network_computes(trained, data_dir):
    """The one-window path (landmarks resampled then normalised, the network folded into numpy products)
    gives the torch network's logits on the evenly resampled window, to float rounding."""
    import torch
    from gesturefsm.hand.recording import load_any
    from gesturefsm.recognize.dynamic.data import track_of

    model = dynamicformats.load(trained[0])
    folded = dynamicnet.FoldedNet(model.net)
    for path in sorted((data_dir / "shrec17" / "gesture_9").glob("finger_*/subject_1[01]/essai_1/skeletons_world.txt")):
        track = track_of(load_any(path)[0])
        track.t[5] = track.t[4]  # a repeated timestamp: dropped as the training windows drop it
        q = dynamicnet.plain(*dynamicnet.window_points(track), model.opts.frames)
        np.testing.assert_allclose(dynamicnet.query_window(track, model.opts.frames), q, atol=1e-5)
        with torch.inference_mode():
            want = model.net.eval()(torch.as_tensor(q[None], dtype=torch.float32))[0].numpy()
        np.testing.assert_allclose(folded(q), want, rtol=1e-4, atol=1e-4)
        assert model.predict([track]).labels[0] in model.classes + ["unknown"]


def test_a_net_fine_tunes_from_another_nets_weights(trained, tmp_path, capsys):
    """--init: the new net starts from the trained one's layers (hand21 is shared, so a SHREC'17 net
    can start a Leap one); its card says so; a method other than net refuses the flag."""
    import torch

    out, test_dir = trained
    tuned = tmp_path / "tuned"
    args = ["train", "dynamic", "--data", str(test_dir), "--method", "net", "--epochs", "1", "--json"]
    assert main([*args, "--init", str(out), "--out", str(tuned)]) == 0
    card = json.loads((tuned / "card.json").read_text())
    assert card["training"]["pretrained"]["classes"] == ["grab", "swipe_right", "swipe_up"]
    assert card["training"]["init"] == str(out)
    # the first members: member k starts from the pre-trained ensemble's member k
    pre, net = (dynamicnet.members_of(dynamicformats.load(m).net)[0] for m in (out, tuned))
    # one epoch at the peak learning rate's first tenth: the first layer moved only a little from its start
    w0, w1 = pre.jcd[0][0][0].weight.detach(), net.jcd[0][0][0].weight.detach()
    assert 0 < float((w1 - w0).norm()) < 0.5 * float(w0.norm())
    assert not torch.equal(w0, w1)
    posed = tmp_path / "posed"
    # the stream that sees the hand's orientation (one network is enough to show it)
    assert main([*args, "--pose", "--members", "1", "--out", str(posed)]) == 0
    model = dynamicformats.load(posed)
    assert model.opts.pose and all(m.pose is not None for m in dynamicnet.members_of(model.net))
    capsys.readouterr()
    knn = ["train", "dynamic", "--data", str(test_dir), "--init", str(out), "--out", str(tmp_path / "k")]
    assert main(knn) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        "--init: only the landmark network starts from a model (train dynamic --method net)"
    )


def _random_net(classes, filters=16, pose=False, seed=0):
    """An untrained network whose batch-norm statistics are away from the identity, so that folding
    them matters."""
    import torch

    torch.manual_seed(seed)
    net = dynamicnet.DDNet(classes, filters, pose=pose)
    with torch.no_grad():
        for m in net.modules():
            if isinstance(m, torch.nn.BatchNorm1d):
                m.running_mean.normal_(0, 0.3), m.running_var.uniform_(0.5, 2.0)
                m.weight.normal_(1, 0.2), m.bias.normal_(0, 0.2)
    return net.eval()


@pytest.mark.parametrize("filters, frames, pose", [(16, 32, True), (32, 48, False)])
def test_the_folded_network_is_the_torch_network_for_every_shape(filters, frames, pose):
    import torch

    net = _random_net(5, filters, pose)
    q = np.random.default_rng(0).normal(size=(frames, 21, 3)).astype(np.float32)
    with torch.inference_mode():
        want = net(torch.from_numpy(q[None]))[0].numpy()
    np.testing.assert_allclose(dynamicnet.FoldedNet(net)(q), want, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("members, pose", [(3, False), (2, True)])
def test_an_ensembles_folded_network_is_its_torch_network(members, pose):
    """All the members in one folded pass give each member's torch logits, and their mean is the
    ensemble's output."""
    import torch

    ens = dynamicnet.Ensemble([_random_net(5, 16, pose, seed=k) for k in range(members)]).eval()
    q = np.random.default_rng(1).normal(size=(32, 21, 3)).astype(np.float32)
    with torch.inference_mode():
        each = ens.member_logits(torch.from_numpy(q[None]))[:, 0].numpy()
        want = ens(torch.from_numpy(q[None]))[0].numpy()
    folded = dynamicnet.FoldedNet(ens)
    assert folded.members == members and len({round(float(e[0]), 3) for e in each}) == members  # apart
    np.testing.assert_allclose(folded.member_logits(q), each, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(folded(q), want, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(want, each.mean(0), rtol=1e-5, atol=1e-6)


@pytest.fixture(scope="module")
def test_data(trained):
    from gesturefsm.hand.dataset import scan
    from gesturefsm.recognize.dynamic.data import load_dynamic

    return load_dynamic(scan(trained[1]))


def test_an_ensemble_is_its_seeded_members_and_saves_and_loads(test_data, tmp_path):
    """Member k trains as the single net of seed k would (so an ensemble's first member is the single
    net); the folder holds every member and loads to the same logits and temperature."""
    import torch

    d = test_data
    one = dynamicnet.train(d.tracks, d.labels, d.users, dynamicnet.NetOptions(epochs=2, members=1), calibrate=False)
    opts = dynamicnet.NetOptions(epochs=2, members=2)
    ens = dynamicnet.train(d.tracks, d.labels, d.users, opts)
    assert isinstance(ens.net, dynamicnet.Ensemble) and ens.card["calibration"]["heldout_users"]
    first, second = ens.net.members
    w = [m.jcd[0][0][0].weight for m in (one.net, first, second)]
    assert torch.equal(w[0], w[1]) and not torch.equal(w[1], w[2])
    dynamicnet.save(ens, tmp_path / "ens")
    back = dynamicformats.load(tmp_path / "ens")
    assert back.opts.members == 2 and back.temperature == ens.temperature and len(back.net.members) == 2
    q = np.array([dynamicnet.plain(*dynamicnet.window_points(t), 32) for t in d.tracks[:5]])
    np.testing.assert_array_equal(back.logits(q), ens.logits(q))
    assert back.predict(d.tracks[:5]).labels == ens.predict(d.tracks[:5]).labels


def test_a_model_folder_from_before_ensembles_still_loads(test_data, tmp_path):
    """A card without ``members`` (written before ensembles) is one network, its weights unprefixed."""
    from safetensors.numpy import load_file

    d = test_data
    m = dynamicnet.train(d.tracks, d.labels, d.users, dynamicnet.NetOptions(epochs=1, members=1), calibrate=False)
    out = dynamicnet.save(m, tmp_path / "old")
    card_path = tmp_path / "old" / "card.json"
    card = json.loads(card_path.read_text())
    del card["options"]["members"]
    card_path.write_text(json.dumps(modelcard.seal(card)))
    assert not any(k.startswith("members.") for k in load_file(tmp_path / "old" / modelcard.WEIGHTS))
    old = dynamicformats.load(out)
    assert old.opts.members == 1 and isinstance(old.net, dynamicnet.DDNet)
    assert old.predict(d.tracks[:3]).labels == m.predict(d.tracks[:3]).labels


def test_the_cli_trains_an_ensemble_and_only_of_the_net(trained, tmp_path, capsys):
    _, test_dir = trained
    args = ["train", "dynamic", "--data", str(test_dir), "--epochs", "1", "--members", "2", "--json"]
    assert main([*args, "--method", "net", "--out", str(tmp_path / "e")]) == 0
    assert json.loads((tmp_path / "e" / "card.json").read_text())["options"]["members"] == 2
    capsys.readouterr()
    assert main([*args, "--out", str(tmp_path / "k")]) == 2  # the kNN model
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        "--members: the networks averaged are the landmark network's (train dynamic --method net or ensemble)"
    )
