"""``run --lerobot DIR``: each run one episode of a LeRobotDataset v3.0, appended, never rewritten;
a dataset of other features refused; a run killed mid-episode leaves the dataset as it was. Read
back by LeRobot's own reader where an interpreter with lerobot is named by
``GESTUREFSM_LEROBOT_PYTHON`` (lerobot pins a torch of its own: a venv apart)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("av")
pytest.importorskip("pyarrow")

import pyarrow.parquet as pq  # noqa: E402

from gesturefsm.cli import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """Two runs of pick_place, two seeds, into one dataset."""
    root = tmp_path_factory.mktemp("lerobot") / "pick_place"
    for seed in ("0", "3"):
        assert main(["run", "pick_place", "--seed", seed, "--lerobot", str(root)]) == 0
    return root


def test_each_run_is_an_episode_appended_to_the_dataset(dataset):
    info = json.loads((dataset / "meta" / "info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["total_episodes"] == 2 and info["fps"] == 30
    data = [pq.read_table(p) for p in sorted((dataset / "data").glob("*/*.parquet"))]
    assert sum(t.num_rows for t in data) == info["total_frames"]
    index = [i for t in data for i in t.column("index").to_pylist()]
    assert index == list(range(info["total_frames"]))  # the global index is the row, as LeRobot reads it
    names = info["features"]["observation.state"]["names"]
    assert names == [f"lbr_iiwa_joint_{i}.pos" for i in range(1, 8)] + ["tool.on"]
    episodes = [pq.read_table(p).to_pylist()[0] for p in sorted((dataset / "meta" / "episodes").glob("*/*.parquet"))]
    assert [e["episode_index"] for e in episodes] == [0, 1]
    assert episodes[1]["dataset_from_index"] == episodes[0]["dataset_to_index"] == episodes[0]["length"]
    result = json.loads(episodes[0]["gesturefsm/result"])
    assert result["success"] and {c["criterion"] for c in result["criteria"]} >= {"box_in_goal(box=box_a)"}
    from gesturefsm.scenario.spec import load_scenario

    assert episodes[0]["tasks"] == [load_scenario(ROOT / "examples" / "pick_place.yaml").description]
    tasks = pq.read_table(dataset / "meta" / "tasks.parquet")
    assert tasks.column("task_index").to_pylist() == [0] and b"pandas" in tasks.schema.metadata


def test_a_dataset_of_other_features_is_refused_and_left_as_it_was(dataset, capsys):
    before = sorted((p, p.stat().st_mtime_ns) for p in dataset.rglob("*") if p.is_file())
    assert main(["run", "pick_place", "--arm", "panda", "--lerobot", str(dataset)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith(f"{dataset}/meta/info.json: a dataset of other features (") and "another arm" in err
    assert sorted((p, p.stat().st_mtime_ns) for p in dataset.rglob("*") if p.is_file()) == before


def test_a_run_killed_mid_episode_leaves_the_dataset_as_it_was(tmp_path):
    root = tmp_path / "ds"
    assert main(["run", "button", "--lerobot", str(root)]) == 0
    info = (root / "meta" / "info.json").read_text()
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "gesturefsm.cli", "run", "button", "--realtime", "--lerobot", str(root)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while not any((root / ".gesturefsm-tmp").glob("*.mp4")):  # its episode under way
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.1)
    time.sleep(1.0)
    proc.send_signal(signal.SIGKILL)  # no chance to finish anything
    proc.wait(60)
    assert (root / "meta" / "info.json").read_text() == info  # one episode, as before
    assert main(["run", "button", "--lerobot", str(root)]) == 0  # the next run drops what was left
    assert json.loads((root / "meta" / "info.json").read_text())["total_episodes"] == 2
    assert not list((root / ".gesturefsm-tmp").glob("*"))


LEROBOT = os.environ.get("GESTUREFSM_LEROBOT_PYTHON")


@pytest.mark.skipif(not LEROBOT, reason="no interpreter with lerobot==0.4.4 named by GESTUREFSM_LEROBOT_PYTHON")
def test_lerobots_own_reader_opens_and_iterates_the_dataset(dataset):
    from gesturefsm.observers.lerobot_dataset import read_with_lerobot

    out = read_with_lerobot(LEROBOT, dataset, every=97)
    info = json.loads((dataset / "meta" / "info.json").read_text())
    assert out["episodes"] == 2 and out["frames"] == info["total_frames"]
    assert out["image"] == [3, 240, 320] and out["state"] == [8] and out["task"]
    assert "observation.images.scene" in out["stats"]


def test_a_study_appends_one_episode_a_run_in_the_operators_order(tmp_path):
    from gesturefsm.runs.study import run_study

    root = tmp_path / "study"
    out = run_study(str(ROOT / "examples" / "button.yaml"), 3, workers=2, lerobot=str(root))
    assert out["lerobot_episodes"] == 3 and not (root / ".gesturefsm-parts").exists()
    info = json.loads((root / "meta" / "info.json").read_text())
    assert info["total_episodes"] == 3
    data = [pq.read_table(p) for p in sorted((root / "data").glob("*/*.parquet"))]
    assert [i for t in data for i in t.column("index").to_pylist()] == list(range(info["total_frames"]))
    assert [t.column("episode_index")[0].as_py() for t in data] == [0, 1, 2]
    lengths = [t.num_rows for t in data]
    episodes = [pq.read_table(p).to_pylist()[0] for p in sorted((root / "meta" / "episodes").glob("*/*.parquet"))]
    assert [e["length"] for e in episodes] == lengths  # seeds 0, 1, 2 in that order, each its own length
