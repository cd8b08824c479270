"""A learned static model in the live loop: it drives the thesis's tasks, and what it does not know never moves the robot."""

from pathlib import Path

import numpy as np
import pytest

from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.synthetic import SyntheticHand, Variability
from gesturefsm.recognize.static import model as staticmodel
from gesturefsm.recognize.static.poseset import pose_features
from gesturefsm.runs.runner import run
from gesturefsm.scenario.spec import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def synthetic_poses(poses, seeds=range(6)):
    x, labels = [], []
    for seed in seeds:
        for name in poses:
            src = SyntheticHand([{"pose": name, "hold": 0.8}], Variability(seed=100 + seed))
            for step in HandPipeline().run(src):
                pf = step.processed.get("right")
                if pf is not None and step.frame.label == name and pf["confidence"] > 0.5:
                    x.append(pose_features(pf.values)[0])
                    labels.append(name)
    return np.array(x), labels


@pytest.fixture(scope="module")
def poses():
    """Five poses, six seeded performances each, through the hand stage: made once."""
    return synthetic_poses(["open_hand", "grab", "point", "pinch", "victory"])


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory, poses):
    x, labels = poses
    m = staticmodel.train(x, labels, "bnn", seed=0)
    return staticmodel.save(m, tmp_path_factory.mktemp("model") / "bnn")


def _scenario(tmp_path, model):
    text = (ROOT / "examples" / "pick_place.yaml").read_text()
    text = text.replace("scene: ../", f"scene: {ROOT}/").replace("behaviour: ../", f"behaviour: {ROOT}/")
    text = text.replace("recognizer: deterministic", f"recognizer: {{model: {model}}}")
    path = tmp_path / "pp.yaml"
    path.write_text(text)
    return load_scenario(path)


def test_pick_and_place_with_the_learned_recognizer(tmp_path, model_dir):
    sc = _scenario(tmp_path, model_dir)
    results = [run(sc, seed=s) for s in range(3)]
    assert all(r.success for r in results), [[c.why for c in r.criteria if not c.ok] for r in results]
    assert all(r.gestures.get("grab", 0) >= 1 for r in results)


def test_a_pose_the_model_never_saw_does_not_pick(tmp_path, poses):
    # no grab: the other poses' samples, as synthetic_poses(["open_hand", "point", "pinch", "victory"])
    # makes them (each pose is its own seeded performance)
    keep = [i for i, name in enumerate(poses[1]) if name != "grab"]
    x, labels = poses[0][keep], [poses[1][i] for i in keep]
    m = staticmodel.train(x, labels, "bnn", seed=0)
    sc = _scenario(tmp_path, staticmodel.save(m, tmp_path / "nograb"))
    r = run(sc, seed=0)
    assert not r.success
    assert "grab" not in r.gestures
    box = next(c for c in r.criteria if c.criterion.startswith("box_in_goal"))
    assert not box.ok
