"""What a user sees when a command cannot do its work: one line and exit 2 for a bad output path,
a quiet end on a closed pipe, 130 on Ctrl-C with what was kept, the commands on a bare call."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gesturefsm import install
from gesturefsm.cli import main

SCRIPT = str(Path(__file__).resolve().parents[1] / "examples" / "pick_place.yaml")


@pytest.fixture
def places(tmp_path):
    (tmp_path / "dir").mkdir()
    (tmp_path / "file").write_text("keep me")
    return tmp_path


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["run", "pick_place", "--log"], "--log"),
        (["recognize", "--jsonl"], "--jsonl"),
        (["features", "--script", SCRIPT, "--csv"], "--csv"),
        (["run", "pick_place", "--snapshot"], "--snapshot"),
    ],
)
def test_an_output_file_that_is_a_folder_or_under_a_file_is_one_line(argv, flag, places, capsys):
    assert main([*argv, str(places / "dir")]) == 2
    assert capsys.readouterr().err == f"{flag}: {places / 'dir'} is a folder; give a file name\n"
    assert main([*argv, str(places / "file" / "x.png")]) == 2
    assert capsys.readouterr().err == f"{flag}: {places / 'file'} is a file, not a folder\n"
    assert (places / "file").read_text() == "keep me"


def test_record_out_under_a_file_is_one_line(capsys):
    assert main(["record", "--out", "/dev/null/x"]) == 2
    assert capsys.readouterr().err == "--out: /dev/null is a file, not a folder\n"


def test_no_new_folder_is_made_at_the_filesystem_root(capsys):
    assert not Path("/nonexistent").exists()
    assert main(["run", "pick_place", "--snapshot", "/nonexistent/dir/x.png"]) == 2
    assert capsys.readouterr().err == (
        "--snapshot: no folder /nonexistent/dir (make it first: gesturefsm makes none at the root)\n"
    )
    assert not Path("/nonexistent").exists()


def test_a_new_folder_under_an_existing_one_is_made_for_the_log(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "button", "--log", "logs/run.jsonl"]) == 0
    assert (tmp_path / "logs" / "run.jsonl").stat().st_size > 0


KINDS = "a recording (.npz, leapjs .json, SHREC'17 .txt) or a video (.avi, .m4v, .mkv, .mov, .mp4, .mpeg, .mpg, .webm)"


def test_replay_of_a_folder_names_every_kind_of_file(places, capsys):
    assert main(["replay", str(places / "dir")]) == 2
    assert capsys.readouterr().err == f"{places / 'dir'}: is a folder; give one file: {KINDS}\n"


@pytest.mark.parametrize("command", ["replay", "recognize"])
def test_a_file_of_no_known_kind_names_every_kind_video_too(command, places, capsys):
    assert main([command, str(places / "file")]) == 2
    assert capsys.readouterr().err == (
        f"{places / 'file'}: not a kind of file gesturefsm reads (no suffix); give {KINDS}\n"
    )


def test_bare_gesturefsm_prints_the_commands(capsys):
    assert main([]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: gesturefsm [-h] [--version] command ...")
    listed = {line.split()[0] for line in err.splitlines() if line.startswith("    ") and line[4] != " "}
    assert listed >= {"run", "check", "init", "examples", "record", "dashboard"}


def test_record_help_says_reps_defaults_to_three(capsys):
    with pytest.raises(SystemExit):
        main(["record", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "repetitions of each gesture (default: 3, so one --script writes LABEL-1, -2, -3)" in out


def _gesturefsm(*args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "gesturefsm.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def test_a_closed_pipe_ends_the_command_quietly():
    read, write = os.pipe()
    os.close(read)  # the reader is gone before anything is written, as `| head` leaves it
    p = subprocess.run(
        [sys.executable, "-m", "gesturefsm.cli", "features", "--names"], stdout=write, stderr=subprocess.PIPE, text=True
    )
    os.close(write)
    assert (p.returncode, p.stderr) == (0, "")


@pytest.mark.slow
def test_ctrl_c_exits_130_saying_what_was_kept(tmp_path):
    log = tmp_path / "run.jsonl"
    # Ctrl-C as at a terminal, however the suite was started: a shell's background job inherits
    # SIGINT ignored, and Python then never turns it into KeyboardInterrupt
    p = _gesturefsm(
        "run",
        "pick_place",
        "--realtime",
        "--log",
        str(log),
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    while not (log.exists() and log.stat().st_size) and time.monotonic() < deadline:
        time.sleep(0.2)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130
    assert err == f"gesturefsm run: interrupted; kept what was written: {log}\n"
    rows = log.read_text().splitlines()
    assert rows and rows[-1].endswith("}")  # whole lines up to the interruption


def test_install_hints_fit_how_gesturefsm_was_installed(monkeypatch):
    monkeypatch.setattr(install, "editable", lambda: False)
    assert install.extra("ros2") == "pip install 'gesturefsm[ros2]'"
    assert install.missing_module("zenoh") == "this needs zenoh: pip install 'gesturefsm[ros2]'"
    monkeypatch.setattr(install, "editable", lambda: True)
    assert install.extra("webcam") == "pip install -e '.[webcam]'"
    assert install.missing_module("torch.nn") == (
        "gesturefsm needs torch: pip install torch==2.13.0 (with no NVIDIA GPU, the CPU build: "
        "pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu)"
    )
    assert install.missing_module("nosuchthing") is None


def test_this_clone_is_an_editable_install():
    assert install.editable() is True
