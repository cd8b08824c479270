"""Rerun recordings (--rerun OUT.rrd), read back with Rerun's own command line (rrd verify, rrd print),
and ``gesturefsm view``, which never starts a viewer here."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rerun")

from gesturefsm.cli import main  # noqa: E402
from gesturefsm.errors import ConfigError  # noqa: E402
from gesturefsm.observers import ObserverSpec  # noqa: E402
from gesturefsm.observers import rerun_recording  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RERUN = str(Path(sys.executable).parent / "rerun")


def rerun_cli(*args: str) -> subprocess.CompletedProcess:
    """Rerun's own command line, as a person would run it."""
    exe = RERUN if Path(RERUN).is_file() else "rerun"
    return subprocess.run([exe, *args], capture_output=True, text=True, timeout=300)


def chunks(path: Path) -> dict[str, list[tuple[int, str]]]:
    """Entity path -> (rows, columns) of every chunk ``rerun rrd print`` lists."""
    out = rerun_cli("rrd", "print", str(path))
    assert out.returncode == 0, out.stderr
    found: dict[str, list] = {}
    for m in re.finditer(r"with (\d+) rows \([^)]*\) - (\S+) - data columns: \[([^\]]*)\]", out.stdout):
        found.setdefault(m.group(2), []).append((int(m.group(1)), m.group(3)))
    return found


def texts(path: Path, entity: str) -> str:
    """Everything ``rerun rrd print -vvv`` shows of one entity's chunks."""
    out = rerun_cli("rrd", "print", "-vvv", str(path)).stdout
    parts = re.split(r"(?=^Chunk\()", out, flags=re.M)
    return "\n".join(p for p in parts if f" - {entity} - " in p.splitlines()[0])


@pytest.fixture(scope="module")
def pick_place(tmp_path_factory):
    """``gesturefsm run pick_place --rerun out.rrd``: the issue's figure, once for the module."""
    out = tmp_path_factory.mktemp("rrd") / "out.rrd"
    code = main(["run", "pick_place", "--rerun", str(out), "--json"])
    return code, out


def test_run_pick_place_writes_a_recording_rerun_verifies(pick_place):
    code, out = pick_place
    assert code == 0
    v = rerun_cli("rrd", "verify", str(out))
    assert v.returncode == 0, v.stderr
    assert "1 file verified without error" in v.stdout + v.stderr


def test_the_recording_holds_the_arm_moving_with_its_meshes(pick_place):
    found = chunks(pick_place[1])
    for i in range(1, 8):
        rows = found[f"/robot/joints/lbr_iiwa_joint_{i}"]
        # a transform every tick of the 14 s run at 100 Hz, with the URDF's frame names
        assert sum(n for n, _ in rows) > 1000
        assert all("Transform3D:child_frame" in c and "Transform3D:quaternion" in c for _, c in rows)
    meshes = [e for e, rows in found.items() if e.startswith("/lbr_iiwa/visual_geometries/")]
    assert len({e.split("/")[3] for e in meshes}) == 9  # links 0-7 and the suction cup
    assert any("Asset3D:blob" in c for e in meshes for _, c in found[e])


def test_another_arm_is_recorded_with_its_own_meshes_and_shown_by_the_layout(tmp_path):
    out = tmp_path / "panda.rrd"
    assert main(["run", "pick_place", "--arm", "panda", "--rerun", str(out)]) == 0
    found = chunks(out)
    assert sum(n for n, _ in found["/robot/joints/panda_joint4"]) > 1000
    links = {e.split("/")[3] for e in found if e.startswith("/panda/visual_geometries/")}
    assert {"panda_link0", "panda_hand", "panda_leftfinger"} <= links
    layout = rerun_recording.RerunRecorder.blueprint(None, arm="panda")  # what the 3-D view is told to show
    assert "+ /panda/**" in str(layout.root_container.contents[0].contents)


def test_the_recording_holds_the_hand_the_gestures_and_the_tool(pick_place):
    found = chunks(pick_place[1])
    assert sum(n for n, _ in found["/hands/right/landmarks"]) > 1000
    assert any("Points3D:positions" in c for _, c in found["/hands/right/landmarks"])
    assert "/hands/right/bones" in found and "/hands/right/palm" in found
    for g in ("grab", "open_hand", "point"):
        assert sum(n for n, c in found[f"/gestures/right/on/{g}"] if "Scalars" in c) > 1000
    assert "/gestures/right/unknown" in found
    for e in ("/scene/tool/reached", "/scene/tool/commanded", "/scene/workspace", "/scene/objects/box_a"):
        assert e in found, e
    assert any(e.startswith("/scene/tool/path/") for e in found)


def test_the_state_log_has_every_transition_with_its_trigger(pick_place):
    log = texts(pick_place[1], "/machine/state")
    assert "interactive/free -> interactive/holding_box on right__grab__onset" in log
    assert "interactive/holding_box -> interactive/free on right__grab__offset" in log
    holds = texts(pick_place[1], "/scene/tool/holds")
    assert "attached box_a" in holds and "released box_a" in holds
    criteria = texts(pick_place[1], "/criteria")
    assert "criterion [ok] box_in_goal(box=box_a)" in criteria


def test_the_blueprint_is_saved_with_the_recording(pick_place):
    found = chunks(pick_place[1])
    assert "/blueprint_panel" in found and any(e.startswith("/container/") for e in found)
    assert any(e.startswith("/view/") for e in found)


def test_a_bad_output_is_refused_before_the_run_and_writes_nothing(tmp_path, capsys):
    assert main(["run", "button", "--rerun", str(tmp_path / "run.txt")]) == 2
    assert f"--rerun: {tmp_path / 'run.txt'}: a Rerun recording ends in .rrd" in capsys.readouterr().err
    assert main(["run", "button", "--rerun", str(tmp_path / "no" / "run.rrd")]) == 2
    assert f"no folder {tmp_path / 'no'}" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_without_the_viz_extra_the_flag_says_which_extra(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "rerun", None)  # import rerun now fails, as where it is not installed
    assert main(["run", "button", "--rerun", str(tmp_path / "run.rrd")]) == 2
    assert "--rerun: --rerun needs the viz extra: pip install 'gesturefsm[viz]'" in capsys.readouterr().err


def test_recognize_records_a_real_hand_and_its_gestures(data_dir, tmp_path):
    rec = data_dir / "guinevere" / "01" / "C_swipe_down-1.json"
    out = tmp_path / "rz.rrd"
    assert main(["recognize", str(rec), "--jsonl", str(tmp_path / "rz.jsonl"), "--rerun", str(out)]) == 0
    assert rerun_cli("rrd", "verify", str(out)).returncode == 0
    found = chunks(out)
    frames = len((tmp_path / "rz.jsonl").read_text().splitlines())
    assert sum(n for n, _ in found["/hands/right/landmarks"]) == frames
    assert "/gestures/right/on/grab" in found
    assert not any(e.startswith("/robot/") for e in found)  # no engine: no arm


def test_replay_records_the_hands(data_dir, tmp_path, capsys):
    out = tmp_path / "rep.rrd"
    rec = data_dir / "guinevere" / "01" / "C_swipe_down-1.json"
    assert main(["replay", str(rec), "--rerun", str(out), "--json"]) == 0
    frames = json.loads(capsys.readouterr().out)["hand_frames"]["right"]
    assert sum(n for n, _ in chunks(out)["/hands/right/landmarks"]) == frames


def test_study_leaves_one_recording_a_run_named_for_its_outcome(tmp_path, capsys):
    d = tmp_path / "runs"
    assert main(["study", "button", "--operators", "1", "--workers", "1", "--rerun", str(d), "--json"]) == 0
    files = sorted(p.name for p in d.iterdir())
    assert files == ["000-pass.rrd"]
    assert rerun_cli("rrd", "verify", str(d / files[0])).returncode == 0


def test_view_says_what_is_wrong_and_starts_no_viewer(tmp_path, monkeypatch, capsys):
    assert main(["view", str(tmp_path / "none.rrd")]) == 2
    assert f"{tmp_path / 'none.rrd'}: no such file" in capsys.readouterr().err
    rrd = tmp_path / "run.rrd"
    rrd.write_bytes(b"")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    assert main(["view", str(rrd)]) == 2
    err = capsys.readouterr().err
    assert "the viewer needs a display (DISPLAY is not set): gesturefsm view --web serves it to a browser" in err
    # no viewer anywhere: not on PATH, not beside the interpreter
    monkeypatch.setattr("shutil.which", lambda name: None)
    monkeypatch.setattr(sys, "executable", str(tmp_path / "python"))
    with pytest.raises(ConfigError, match=r"no Rerun viewer installed: pip install 'gesturefsm\[viz\]'"):
        rerun_recording.viewer_command(str(rrd))
    assert main(["view", str(rrd), "--web"]) == 2


def test_a_video_source_records_the_camera_image_with_the_landmarks_over_it(data_dir, tmp_path):
    pytest.importorskip("mediapipe", reason="the camera path needs the webcam extra")
    cv2 = pytest.importorskip("cv2")
    clip = tmp_path / "clip.mp4"
    cap = cv2.VideoCapture(str(data_dir / "video" / "hand.mp4"))
    w = cv2.VideoWriter(str(clip), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (640, 360))
    for _ in range(30):
        w.write(cv2.resize(cap.read()[1], (640, 360)))
    w.release()
    cap.release()
    out = tmp_path / "video.rrd"
    lines = tmp_path / "video.jsonl"
    assert (
        main(["recognize", "--source", "video", "--file", str(clip), "--jsonl", str(lines), "--rerun", str(out)]) == 0
    )
    assert rerun_cli("rrd", "verify", str(out)).returncode == 0
    found = chunks(out)
    images = found["/camera/image"]
    assert sum(n for n, _ in images) == 30 and all("EncodedImage:blob" in c for _, c in images)
    seen = sum(json.loads(x)["hand"] for x in lines.read_text().splitlines())
    assert seen > 20  # the right hand is in nearly every frame
    assert sum(n for n, _ in found["/camera/image/right/landmarks"]) == seen
    assert "/camera/image/right/bones" in found
    assert any(e.startswith("/view/") for e in found)
    views = texts(out, next(e for e in found if e.startswith("/view/") and "camera" in texts(out, e)))
    assert "[2D]" in views and "[/camera/image]" in views  # the layout shows the image


def test_the_dashboards_live_loop_records_as_a_run_does_with_its_safety_events(tmp_path):
    from gesturefsm import shipped
    from gesturefsm.ui.dashboard import build

    out = tmp_path / "session.rrd"
    observers = [ObserverSpec("rerun", str(out))]
    loop, what, problem = build(
        scenario=str(shipped.scenario("button")), realtime=False, seconds=3.0, observers=observers
    )
    assert problem is None
    (rrd,) = loop.observers
    assert isinstance(rrd, rerun_recording.RerunRecorder)
    loop.commands.put(("estop",))  # taken between the first ticks, as the dashboard's e key is
    loop.run()  # in this thread, as the dashboard's worker runs it
    assert loop.finish_observers() == [f"wrote {out} (gesturefsm view {out})"]
    assert loop.error is None and rrd.error is None
    assert rerun_cli("rrd", "verify", str(out)).returncode == 0
    found = chunks(out)
    assert sum(n for n, _ in found["/robot/joints/lbr_iiwa_joint_4"]) == 300  # 3 s at 100 Hz
    assert "/machine/state" in found and "/hands/right/landmarks" in found
    assert re.search(r"\[WARN\] +┆ \[estop on at 0\.0\d s\]", texts(out, "/safety"))
    assert "/safety/estop" in found  # marked as a series too


def test_sigterm_stops_a_run_as_ctrl_c_does_and_the_recording_stays_whole(tmp_path):
    import os
    import signal
    import time

    out = tmp_path / "stopped.rrd"
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "gesturefsm.cli", "run", "pick_place", "--realtime", "--rerun", str(out)],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not (out.exists() and out.stat().st_size > 10_000):  # the run is under way
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read() if proc.poll() else "no start"
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    assert err.strip().splitlines()[-1] == f"gesturefsm run: terminated (SIGTERM); kept what was written: {out}"
    v = rerun_cli("rrd", "verify", str(out))
    assert v.returncode == 0, v.stderr


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: p.mkdir(), "is a folder; give a file name"),
        (lambda p: p.symlink_to("/dev/full"), "cannot write the recording: "),
    ],
)
def test_a_recording_that_cannot_be_written_is_one_line_and_exit_2(tmp_path, capsys, make, message):
    out = tmp_path / "out.rrd"
    make(out)
    assert main(["run", "pick_place", "--rerun", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert [line for line in err if line.startswith("--rerun: ")] and message in err[0], err
