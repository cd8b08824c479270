"""A damaged journal costs at most the chunk that holds the damage: ``record --recover`` keeps every
chunk whose CRC and contents are valid, re-synchronises after a bad one, says how many frames it
kept and lost, and keeps the ``.part`` unless all of it was recovered."""

import io
import json
import os
import signal
import struct
import subprocess
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.hand import recording
from gesturefsm.hand.frame import Frame
from gesturefsm.hand.recording import RecordingWriter, load_recording, part_path, save_recording
from gesturefsm.hand.synthetic import SyntheticHand, Variability

ROOT = Path(__file__).resolve().parents[1]
CHUNK = 10
CHUNKS = 46


def _frames(n):
    src = list(SyntheticHand([{"pose": "point", "hold": 1.0}], Variability(seed=1)))
    return [Frame(k * 0.01, src[k % len(src)].hands, k, False, "point") for k in range(n)]


def _journal(tmp_path):
    """A journal of CHUNKS chunks of CHUNK frames, left as a crash leaves it; its record offsets."""
    target = tmp_path / "u" / "point-1.npz"
    w = RecordingWriter(target, chunk_frames=CHUNK, user="u", label="point")
    w.extend(_frames(CHUNK * CHUNKS))
    w.flush()
    w._fh.close()  # no close(): the journal stays, as after a kill
    data = part_path(target).read_bytes()
    offsets, pos = [], 0
    while pos < len(data):
        offsets.append(pos)
        pos += recording._RECORD.size + recording._RECORD.unpack_from(data, pos)[1]
    assert len(offsets) == CHUNKS + 1  # the header record, then the chunks
    return target, offsets


def _recover(tmp_path, capsys):
    code = main(["record", "--recover", str(tmp_path), "--json"])
    out = capsys.readouterr()
    return code, json.loads(out.out.strip().splitlines()[-1])["recovered"], out.err


def _flip(path, at):
    data = bytearray(path.read_bytes())
    data[at] ^= 0xFF
    path.write_bytes(bytes(data))


def test_a_flipped_byte_in_chunk_4_costs_chunk_4_only(tmp_path, capsys):
    target, offsets = _journal(tmp_path)
    _flip(part_path(target), offsets[4] + recording._RECORD.size + 50)  # inside chunk 4's payload
    code, (done,), err = _recover(tmp_path, capsys)
    assert code == 0
    assert (done["frames"], done["frames_lost"], done["chunks"], done["chunks_lost"]) == (450, 10, 45, 1)
    assert done["part_kept"] and part_path(target).exists()  # the damaged bytes are still there to study
    frames, header = load_recording(target)
    ids = [f.id for f in frames]
    assert ids == [k for k in range(CHUNK * CHUNKS) if not 30 <= k < 40] and header["frames_lost"] == 10
    assert f"{target}: recovered 450 frames (45 chunks), lost 10 frames (1 chunks, " in err
    assert f"kept {part_path(target)}: delete it when done" in err
    assert "(frames 30-40): CRC mismatch, skipped" in err
    # the kept .part is not recovered over the recording made of it, unless asked
    code, (again,), _ = _recover(tmp_path, capsys)
    assert code == 1 and again["error"] == (
        f"{part_path(target)}: point-1.npz already exists (recovered before?): delete the .part once you are "
        "done with it, or pass --overwrite to recover it again"
    )
    assert main(["record", "--recover", str(tmp_path), "--overwrite"]) == 0 and len(load_recording(target)[0]) == 450


@pytest.mark.parametrize("where", [0, 12, 30])  # the magic, the payload length, the header's CRC
def test_a_damaged_record_header_is_skipped_by_resynchronising(tmp_path, capsys, where):
    target, offsets = _journal(tmp_path)
    _flip(part_path(target), offsets[7] + where)
    code, (done,), err = _recover(tmp_path, capsys)
    assert code == 0 and (done["frames"], done["frames_lost"]) == (450, 10) and done["part_kept"]
    assert [f.id for f in load_recording(target)[0]][60:61] == [70]  # chunk 7 (frames 60-69) is the gap
    assert "not a record (damaged), skipped" in err


def _chunk_payload(frames, drop=None, **arrays):
    """A chunk's payload as the writer makes it, with ``drop`` left out or ``arrays`` replaced."""
    a, labels = recording._arrays(frames)
    a["header"] = np.frombuffer(json.dumps({"labels": labels}).encode(), dtype=np.uint8)
    a.update(arrays)
    a.pop(drop, None)
    buf = io.BytesIO()
    np.savez_compressed(buf, **a)
    return buf.getvalue()


def _replace_record(path, offsets, k, payload):
    """Record ``k`` replaced by ``payload`` under valid CRCs (contents, not bits, are wrong)."""
    data = path.read_bytes()
    _, n, first, frames, _, _ = recording._RECORD.unpack_from(data, offsets[k])
    head = recording._RECORD.pack(recording._MAGIC, len(payload), first, frames, zlib.crc32(payload), 0)
    head = head[:-4] + struct.pack("<I", zlib.crc32(head[:-4]))
    end = offsets[k] + recording._RECORD.size + n
    path.write_bytes(data[: offsets[k]] + head + payload + data[end:])


@pytest.mark.parametrize(
    "change, why",
    [
        ({"drop": "joints"}, "field joints is missing"),
        ({"hand_frame": np.full(CHUNK, 99, dtype=np.int64)}, "field hand_frame points outside the frames"),
        ({"hand_side": np.full(CHUNK, 7, dtype=np.int8)}, "field hand_side must be 0 (left) or 1 (right)"),
        ({"header": np.frombuffer(b"[1]", dtype=np.uint8)}, "header must be a JSON object, got a list"),
    ],
)
def test_a_crc_valid_chunk_with_bad_contents_is_skipped_like_the_loader_refuses_it(tmp_path, capsys, change, why):
    target, offsets = _journal(tmp_path)
    _replace_record(part_path(target), offsets, 4, _chunk_payload(_frames(CHUNK), **change))
    code, (done,), err = _recover(tmp_path, capsys)
    assert code == 0 and (done["frames"], done["frames_lost"]) == (450, 10) and done["part_kept"]
    assert f"(frames 30-40): {why}, skipped" in err
    assert len(load_recording(target)[0]) == 450


def test_a_journal_cut_mid_chunk_keeps_every_chunk_before_the_cut(tmp_path, capsys):
    target, offsets = _journal(tmp_path)
    part = part_path(target)
    os.truncate(part, offsets[-1] + 100)  # the last chunk's write was cut short
    code, (done,), err = _recover(tmp_path, capsys)
    assert code == 0 and (done["frames"], done["frames_lost"], done["part_kept"]) == (450, 10, True)
    assert "(frames 450-460): cut short" in err


def test_an_intact_journal_is_recovered_whole_and_removed(tmp_path, capsys):
    target, _ = _journal(tmp_path)
    code, (done,), err = _recover(tmp_path, capsys)
    assert code == 0 and (done["frames"], done["frames_lost"], done["part_kept"]) == (460, 0, False)
    assert (
        not part_path(target).exists() and err.strip() == f"{target}: recovered 460 frames (46 chunks), lost 0 frames"
    )
    assert "frames_lost" not in load_recording(target)[1]


@pytest.mark.parametrize("where", [0, recording._RECORD.size + 3])  # the journal's magic, its header's JSON
def test_a_damaged_header_record_keeps_the_frames_and_says_the_meta_is_lost(tmp_path, capsys, where):
    target, offsets = _journal(tmp_path)
    _flip(part_path(target), where)
    code, (done,), err = _recover(tmp_path, capsys)
    assert code == 0 and (done["frames"], done["frames_lost"], done["part_kept"]) == (460, 0, True)
    assert "the recording's meta is lost" in err
    assert "label" not in load_recording(target)[1]


def test_a_file_that_is_no_journal_is_an_error_and_is_left_alone(tmp_path, capsys):
    part = tmp_path / "u" / "x.npz.part"
    part.parent.mkdir()
    part.write_bytes(b"GFSMCHNK" + bytes(100))
    code, (done,), _ = _recover(tmp_path, capsys)
    assert code == 1 and "a version 1 journal" in done["error"] and part.exists()


def test_a_writer_that_fails_keeps_its_buffered_frames_on_disk(tmp_path):
    target = tmp_path / "r.npz"
    with pytest.raises(KeyboardInterrupt):
        with RecordingWriter(target, chunk_frames=100, user="u") as w:
            w.extend(_frames(42))
            raise KeyboardInterrupt
    assert recording.finish(part_path(target), target)[1]["frames"] == 42


def test_a_source_that_fails_before_a_frame_leaves_no_part(tmp_path):
    target = tmp_path / "r.npz"
    with pytest.raises(RuntimeError):
        with RecordingWriter(target, user="u"):
            raise RuntimeError("the camera did not open")
    assert not part_path(target).exists() and not target.exists()


def test_recording_a_replayed_source_killed_mid_way_keeps_its_chunks(tmp_path, capsys):
    """``record --source replay`` (the path video, webcam and Leap recordings take) writes the
    journal as frames arrive: a SIGKILL leaves chunks to recover, not nothing."""
    src = save_recording(tmp_path / "src.npz", _frames(3000), user="u", label="point")
    out = tmp_path / "data"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    argv = [
        "record",
        "--source",
        "replay",
        "--file",
        str(src),
        "--realtime",
        "--label",
        "point",
        "--user",
        "me",
        "--out",
        str(out),
    ]
    child = subprocess.Popen([sys.executable, "-m", "gesturefsm.cli", *argv], env=env, stderr=subprocess.DEVNULL)
    part = part_path(out / "me" / "point-1.npz")
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not part.exists() or part.stat().st_size < 20_000):
            time.sleep(0.1)  # several chunks of a second each on disk
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    assert part.exists() and not part.with_name("point-1.npz").exists()
    code, (done,), _ = _recover(out, capsys)
    assert code == 0 and done["frames"] >= 100 and done["frames"] % 100 == 0
    frames, header = load_recording(out / "me" / "point-1.npz")
    assert header["source"] == "ReplaySource" and [f.id for f in frames] == list(range(len(frames)))


def _records_of(path, offsets):
    data = path.read_bytes()
    ends = offsets[1:] + [len(data)]
    return data, [data[a:b] for a, b in zip(offsets, ends)]


def test_a_chunk_written_twice_is_kept_once(tmp_path, capsys):
    target, offsets = _journal(tmp_path)
    part = part_path(target)
    data, recs = _records_of(part, offsets)
    part.write_bytes(b"".join(recs[:5] + [recs[4]] + recs[5:]))  # chunk 4 (frames 30-40) again after itself
    code, (done,), err = _recover(tmp_path, capsys)
    assert code == 0 and (done["frames"], done["frames_lost"], done["part_kept"]) == (460, 0, True)
    assert "(frames 30-40): repeats or comes before frames already kept, skipped" in err
    frames, _ = load_recording(target)
    assert [f.id for f in frames] == list(range(460))  # every frame once, in order


def test_swapped_chunks_keep_the_frames_in_order_and_say_what_was_lost(tmp_path, capsys):
    target, offsets = _journal(tmp_path)
    part = part_path(target)
    data, recs = _records_of(part, offsets)
    part.write_bytes(b"".join(recs[:5] + [recs[6], recs[5]] + recs[7:]))  # frames 50-60 before 40-50
    code, (done,), err = _recover(tmp_path, capsys)
    assert code == 0 and (done["frames"], done["frames_lost"], done["part_kept"]) == (450, 10, True)
    frames, _ = load_recording(target)
    t = [f.timestamp for f in frames]
    assert all(b > a for a, b in zip(t, t[1:]))  # what was kept replays: no frame dropped as out of time


@pytest.mark.parametrize("times, why", [("nan", "timestamps not finite"), ("back", "timestamps that do not increase")])
def test_a_crc_valid_chunk_whose_times_would_not_replay_is_skipped(tmp_path, capsys, times, why):
    target, offsets = _journal(tmp_path)
    frames = _frames(CHUNK * 5)[40:50]
    if times == "nan":
        frames = [
            Frame(float("nan") if k == 3 else f.timestamp, f.hands, f.id, False, f.label) for k, f in enumerate(frames)
        ]
    else:
        frames = [Frame(0.01 * (50 - k), f.hands, f.id, False, f.label) for k, f in enumerate(frames)]
    _replace_record(part_path(target), offsets, 5, _chunk_payload(frames))
    code, (done,), err = _recover(tmp_path, capsys)
    assert code == 0 and (done["frames"], done["frames_lost"], done["part_kept"]) == (450, 10, True)
    assert f"(frames 40-50): {why}, skipped" in err
    kept, _ = load_recording(target)
    assert len(kept) == 450  # and the reader keeps every one of them


def test_a_journal_longer_than_the_reader_takes_is_cut_at_its_limit_and_kept(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(recording, "MAX_FRAMES", 200)  # the reader's limit, made small enough to reach here
    target, _ = _journal(tmp_path)
    code, (done,), err = _recover(tmp_path, capsys)
    assert code == 0 and (done["frames"], done["frames_lost"], done["part_kept"]) == (200, 260, True)
    assert "past the reader's limit of 200 frames, not kept" in err
    assert len(load_recording(target)[0]) == 200  # a recording the reader takes, never one it refuses
