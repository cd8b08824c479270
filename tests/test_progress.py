"""Long work shows its progress on stderr: a bar on a terminal, a line each tenth when piped,
and never anything on stdout (with --json, stdout is the one JSON object)."""

import io
import json
import re
from pathlib import Path

from gesturefsm.cli import main
from gesturefsm.progress import Progress, epochs, track

ROOT = Path(__file__).resolve().parents[1]
LINE = re.compile(r"^(?P<what>[^:]+): (?P<done>\d+)/(?P<total>\d+) (?P<unit>\w+) \((?P<pct>\d+)%\), \d+ s(, .*)?$")


def test_piped_progress_is_one_line_each_tenth_of_the_way():
    out = io.StringIO()
    with Progress("reading data/", 25, "files", stream=out, tty=False) as p:
        for _ in range(25):
            p.advance()
    lines = out.getvalue().splitlines()
    assert [LINE.match(x)["done"] for x in lines] == ["3", "5", "8", "10", "13", "15", "18", "20", "23", "25"]
    assert lines[-1].startswith("reading data/: 25/25 files (100%), ")


def test_a_terminal_gets_a_bar_redrawn_in_place():
    out = io.StringIO()
    with Progress("study", 3, "runs", stream=out, tty=True) as p:
        for _ in range(3):
            p.advance(note="ok")
    text = out.getvalue()
    assert "\r" in text and "━" in text and "3/3" in text and text.count("\n") == 1


def test_training_progress_restarts_for_each_fit_and_shows_the_loss():
    out = io.StringIO()
    show = epochs(stream=out, tty=False, steps=2)
    for fit in range(2):  # a calibration fit, then the final one
        for ep in range(1, 5):
            show(ep, 4, 1.0 / ep)
    lines = out.getvalue().splitlines()
    assert [line.split(",")[0] for line in lines] == ["training: 2/4 epochs (50%)", "training: 4/4 epochs (100%)"] * 2
    assert lines[1].endswith(", loss 0.2500")


def test_track_yields_every_item_in_order():
    out = io.StringIO()
    assert list(track(iter("abcd"), "letters", stream=out, tty=False, steps=1)) == list("abcd")
    assert out.getvalue().startswith("letters: 4/4 (100%), ")


def test_eval_over_many_files_reports_reading_them_on_stderr_only(tmp_path, capsys):
    assert (
        main(
            [
                "record",
                "--source",
                "synthetic",
                "--out",
                str(tmp_path),
                "--user",
                "u1",
                "--reps",
                "2",
                "--script",
                str(_script(tmp_path)),
                "--label",
                "grab",
            ]
        )
        == 0
    )
    capsys.readouterr()
    assert main(["eval", "--data", str(tmp_path), "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["recordings"] == 2  # stdout: the JSON object alone
    reading = [m for m in map(LINE.match, err.splitlines()) if m]
    assert reading and reading[-1]["what"] == f"reading {tmp_path}" and reading[-1]["pct"] == "100"


def _script(folder: Path) -> Path:
    p = folder.parent / "grab_script.yaml"
    p.write_text("steps:\n  - {pose: grab, hold: 0.5}\n")
    return p


def test_tuning_reports_each_threshold_and_the_accuracy_so_far(tmp_path):
    from gesturefsm.hand.dataset import scan
    from gesturefsm.hand.recording import save_recording
    from gesturefsm.hand.synthetic import SyntheticHand, Variability
    from gesturefsm.learn.evaluate import prepare
    from gesturefsm.recognize.rules.gestureset import load_gestures
    from gesturefsm.learn.tune import tune
    from gesturefsm.recognize.rules.thresholds import Threshold

    gs = load_gestures()
    (tmp_path / "u1").mkdir()
    save_recording(
        tmp_path / "u1" / "grab-1.npz", list(SyntheticHand([{"pose": "grab", "hold": 0.3}], Variability(seed=1)))
    )
    data = prepare(scan(tmp_path), {}, set(gs.names))
    calls = []
    tune(gs, data, passes=2, progress=lambda done, total, note: calls.append((done, total, note)))
    steps = len(Threshold.every(gs.raw))
    assert calls[0] == (0, 2 * steps, "")
    assert calls[-1][0] == calls[-1][1] == 2 * steps
    assert all(re.fullmatch(r"(pass [12]|converged), accuracy \d+\.\d%", n) for _, _, n in calls[1:])


def test_a_study_reports_each_run_on_stderr_and_only_json_on_stdout(capsys):
    assert main(["study", "button", "--operators", "2", "--workers", "1", "--json"]) == 0
    out, err = capsys.readouterr()
    assert len(json.loads(out)["operators"]) == 2
    runs = [m.group(0).split(",")[0] for m in map(LINE.match, err.splitlines()) if m]
    assert runs == ["study: 1/2 runs (50%)", "study: 2/2 runs (100%)"]
