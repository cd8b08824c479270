"""The hand commands as a user runs them: replay, record, features, and the live source."""

import json

import pytest

from gesturefsm.cli import main
from gesturefsm.errors import DeviceError
from gesturefsm.hand.features import FEATURE_NAMES


def _last_json(capsys):
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_replay_synthetic_prints_a_summary_and_json(capsys):
    assert main(["replay", "--source", "synthetic", "--seed", "3", "--json"]) == 0
    out = _last_json(capsys)
    assert out["source"] == "SyntheticHand"
    assert out["frames_in"] > 4000 and out["hand_frames"]["right"] > 4000
    assert out["labels"]["grab"] > 50 and out["labels"]["swipe_left"] > 20


def test_replay_a_real_recording(capsys, data_dir):
    assert main(["replay", str(data_dir / "guinevere" / "02" / "swipe_left#palm-1.json"), "--json"]) == 0
    out = _last_json(capsys)
    assert out["source"] == "ReplaySource" and out["hand_frames"]["right"] > 20


def test_features_names_and_csv(tmp_path, capsys, data_dir):
    assert main(["features", "--names"]) == 0
    assert capsys.readouterr().out.split() == list(FEATURE_NAMES)
    csv = tmp_path / "f.csv"
    assert (
        main(["features", str(data_dir / "mmhgr" / "user_03" / "two.json"), "--set", "author_v1", "--csv", str(csv)])
        == 0
    )
    lines = csv.read_text().splitlines()
    assert lines[0].split(",")[:3] == ["t", "v1.wrist.pitch", "v1.wrist.yaw"]
    assert len(lines) > 5 and len(lines[1].split(",")) == 58


def test_usage_errors_exit_2(capsys):
    assert main(["replay", "--source", "kinect"]) == 2
    assert capsys.readouterr().err.strip() == (
        "--source: unknown source 'kinect' (known: leap, leapjs, replay, synthetic, video, webcam)"
    )
    assert main(["replay", "--source", "webcm"]) == 2
    assert "did you mean 'webcam'?" in capsys.readouterr().err
    assert main(["replay", "--source", "replay"]) == 2
    assert capsys.readouterr().err.strip() == "--file: --source replay needs --file RECORDING"


def test_live_leap_without_bindings_says_how_to_install(capsys):
    try:
        import leap  # noqa: F401

        pytest.skip("Ultraleap bindings are installed here")
    except ImportError:
        pass
    from gesturefsm.hand.leap_live import LeapLiveSource

    with pytest.raises(DeviceError, match="Ultraleap's Python bindings"):
        LeapLiveSource()
    assert main(["replay", "--source", "leap"]) == 2
    assert "leapc-python-bindings" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["study", "examples/button.yaml", "--operators", "0"],
            "gesturefsm study: argument --operators: must be >= 1, got 0",
        ),
        (
            ["study", "examples/button.yaml", "--workers", "-1"],
            "gesturefsm study: argument --workers: must be >= 0, got -1",
        ),
        (["run", "examples/button.yaml", "--seed", "-5"], "gesturefsm run: argument --seed: must be >= 0, got -5"),
        (["bench", "ik", "--goals", "0"], "gesturefsm bench: argument --goals: must be >= 1, got 0"),
        (
            ["train", "static", "--data", "x", "--out", "y", "--epochs", "0"],
            "gesturefsm train: argument --epochs: must be >= 1, got 0",
        ),
        (["record", "--out", "x", "--reps", "-1"], "gesturefsm record: argument --reps: must be >= 1, got -1"),
    ],
)
def test_a_bad_count_is_one_line_and_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    assert capsys.readouterr().err.strip().splitlines() == [message]


def test_version_and_a_help_that_says_where_to_start(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.startswith("gesturefsm ")
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "gesturefsm run pick_place  " in capsys.readouterr().out


def test_json_output_is_only_json_on_stdout(capsys):
    import json

    assert main(["ik", "--pos", "0.5", "0", "0.1", "--quat", "1", "0", "0", "0", "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["converged"] is True  # the whole of stdout parses
    assert "converged" in err


def test_gui_without_a_display_is_one_line_not_a_hang(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", "examples/button.yaml", "--gui"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "--gui: needs a display (DISPLAY is not set): run without --gui, headless"
    ]
