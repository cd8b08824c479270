"""Recording is crash-safe: frames are on disk as they arrive, a SIGKILL loses at most a chunk."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import DataError
from gesturefsm.hand.recording import RecordingWriter, load_recording, part_path, save_recording
from gesturefsm.hand.synthetic import SyntheticHand, Variability

ROOT = Path(__file__).resolve().parents[1]

# a recorder that never ends: frames as a live sensor gives them, a line after each chunk is on disk
CHILD = """
import sys, time
from gesturefsm.hand.recording import RecordingWriter
from gesturefsm.hand.synthetic import SyntheticHand, Variability
frames = list(SyntheticHand([{"pose": "grab", "hold": 0.5}], Variability(seed=2)))
w = RecordingWriter(sys.argv[1], chunk_frames=20, user="u", label="grab")
k = 0
while True:
    for f in frames:
        before = w.frames_written
        w.add(type(f)(k * 0.01, f.hands, k, f.independent, f.label))
        k += 1
        if w.frames_written != before:
            print(w.frames_written, flush=True)
"""


def _frames(seconds=0.5, seed=0):
    return list(SyntheticHand([{"pose": "point", "hold": seconds}], Variability(seed=seed)))


def test_sigkill_mid_recording_keeps_every_complete_chunk(tmp_path, capsys):
    target = tmp_path / "u" / "grab-1.npz"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(target)], stdout=subprocess.PIPE, text=True, env=env)
    try:
        written = 0
        while written < 200:  # wait on the condition (ten chunks on disk), not on the clock
            line = child.stdout.readline()
            assert line, "the recorder died"
            written = int(line)
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    assert not target.exists() and part_path(target).exists()  # only the temporary name, never a torn .npz
    # loading the folder reports the half-written file and skips it, it does not break
    from gesturefsm.hand.dataset import scan

    save_recording(tmp_path / "u" / "point-1.npz", _frames(), user="u", label="point")
    assert [f.path.name for f in scan(tmp_path)] == ["point-1.npz"]
    assert "grab-1.npz.part: skipped: a half-written recording" in capsys.readouterr().err
    # recovery keeps every complete chunk
    assert main(["record", "--recover", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["recovered"]
    assert len(out) == 1 and out[0]["frames"] >= written and out[0]["frames"] % 20 == 0
    frames, header = load_recording(target)
    assert len(frames) == out[0]["frames"] and header["recovered"] is True and header["label"] == "grab"
    np.testing.assert_array_equal([f.timestamp for f in frames], np.arange(len(frames)) * 0.01)
    assert not part_path(target).exists()


def test_frames_are_on_disk_before_the_recording_ends(tmp_path):
    w = RecordingWriter(tmp_path / "r.npz", chunk_frames=10, user="u")
    frames = _frames()
    w.extend(frames[:25])
    size = part_path(tmp_path / "r.npz").stat().st_size
    assert w.frames_written == 20 and size > 1000  # two chunks written and flushed
    w.extend(frames[25:])
    path = w.close()
    assert len(load_recording(path)[0]) == len(frames) and not part_path(path).exists()


def test_a_truncated_recording_in_a_folder_is_reported_and_skipped(tmp_path, capsys):
    good = save_recording(tmp_path / "u" / "point-1.npz", _frames(), user="u", label="point")
    bad = tmp_path / "u" / "point-2.npz"
    bad.write_bytes(good.read_bytes()[:3000])  # what the old writer left after a SIGKILL
    assert main(["eval", "--data", str(tmp_path), "--json"]) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out.strip().splitlines()[-1])
    assert sum(map(sum, report["confusion"])) > 0  # the good file was scored
    line = next(ln for ln in captured.err.splitlines() if str(bad) in ln)
    assert line.startswith(f"{bad}: not a gesturefsm recording (truncated or not an .npz)") and line.endswith(
        ": skipped"
    )


def test_recording_never_overwrites_an_existing_file_unasked(tmp_path, capsys):
    script = tmp_path / "wave.yaml"
    script.write_text("steps:\n  - {pose: point, hold: 0.2}\n")
    args = ["record", "--out", str(tmp_path), "--reps", "1", "--script", str(script)]
    assert main(args) == 0
    before = (tmp_path / "synthetic_00" / "wave-1.npz").read_bytes()
    capsys.readouterr()
    assert main(args) == 2
    assert (
        capsys.readouterr().err.strip()
        == f"{tmp_path / 'synthetic_00' / 'wave-1.npz'}: already exists (pass --overwrite to replace it)"
    )
    assert (tmp_path / "synthetic_00" / "wave-1.npz").read_bytes() == before
    assert main(args + ["--overwrite", "--seed", "3"]) == 0
    assert (tmp_path / "synthetic_00" / "wave-1.npz").read_bytes() != before


def test_a_writer_refuses_to_start_over_a_half_written_file(tmp_path):
    w = RecordingWriter(tmp_path / "r.npz", chunk_frames=5)
    w.extend(_frames()[:7])  # and then the process dies (nothing closes it)
    with pytest.raises(
        DataError,
        match=r"r.npz.part: a half-written recording is in the way: keep what it holds "
        r"with gesturefsm record --recover",
    ):
        RecordingWriter(tmp_path / "r.npz")
