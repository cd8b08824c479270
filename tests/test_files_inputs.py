"""Every input file is opened as a regular file within a size limit: links to /dev/zero, FIFOs,
devices and sparse giants are one line and exit 2, in bounded time; non-UTF-8 text is one line."""

import json
import os
import threading

import pytest

from gesturefsm import inputfile
from gesturefsm.cli import main
from gesturefsm.errors import ConfigError, DataError
from gesturefsm.hand import shrec
from gesturefsm.hand.recording import load_any
from gesturefsm.recognize import modelcard

SKELETON = " ".join(["0.1"] * 66) + "\n"


def _error_line(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def _shrec_folder(root, listing: bytes, skeleton: bytes = SKELETON.encode() * 3):
    seq = root / "gesture_1" / "finger_1" / "subject_1" / "essai_1"
    seq.mkdir(parents=True)
    (root / "train_gestures.txt").write_bytes(listing)
    (seq / shrec.SKELETON_FILE).write_bytes(skeleton)
    return seq / shrec.SKELETON_FILE


@pytest.mark.parametrize("name", ["r.npz", "r.json", "skeletons_world.txt"])
def test_a_link_to_dev_zero_is_refused_before_a_byte_is_read(tmp_path, capsys, name):
    f = tmp_path / name
    f.symlink_to("/dev/zero")
    assert _error_line(capsys, ["replay", "--file", str(f)]).endswith(
        f"{f}: is a character device, not a "
        + {"r.npz": "recording", "r.json": "JSON file", "skeletons_world.txt": "SHREC'17 skeleton file"}[name]
    )


@pytest.mark.parametrize("name", ["r.npz", "r.json", "skeletons_world.txt", "b.yaml"])
def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path, name):
    f = tmp_path / name
    os.mkfifo(f)
    result = {}

    def load():
        try:
            (inputfile.read_bytes(f, 100, ConfigError) if name == "b.yaml" else load_any(f))
        except ConfigError as e:
            result["error"] = str(e)

    t = threading.Thread(target=load, daemon=True)
    t.start()
    t.join(5)
    assert not t.is_alive(), "opening a FIFO waited for a writer"
    assert result["error"].startswith(f"{f}: is a FIFO (named pipe), not a ")


def test_check_refuses_a_fifo_behaviour_in_one_line(tmp_path, capsys):
    f = tmp_path / "b.yaml"
    os.mkfifo(f)
    assert _error_line(capsys, ["check", str(f)]) == f"{f}: is a FIFO (named pipe), not a YAML file"


def test_a_sparse_giant_listing_is_refused_by_its_size(tmp_path, capsys):
    skel = _shrec_folder(tmp_path, b"1 1 1 1 1 1 3\n")
    with open(tmp_path / "train_gestures.txt", "r+b") as fh:
        fh.truncate(512 * 2**20)  # 512 MB of holes: no disk used, a naive read takes it all
    limit = shrec.MAX_LISTING_BYTES
    msg = f"{tmp_path / 'train_gestures.txt'}: {512 * 2**20} bytes is over the size limit of {limit} for a SHREC'17 listing"
    with pytest.raises(DataError) as e:
        shrec.read_listing(tmp_path / "train_gestures.txt")
    assert str(e.value) == msg
    assert _error_line(capsys, ["replay", "--file", str(skel)]) == msg


def test_a_huge_skeleton_file_is_refused_by_its_size(tmp_path):
    skel = _shrec_folder(tmp_path, b"1 1 1 1 1 1 3\n")
    with open(skel, "r+b") as fh:
        fh.truncate(2**30)
    with pytest.raises(DataError, match=r"skeletons_world.txt: 1073741824 bytes is over the size limit of \d+"):
        shrec.read_skeletons(skel)


def test_non_utf8_shrec_files_are_one_line_naming_the_line(tmp_path, capsys):
    skel = _shrec_folder(tmp_path, b"1 1 1 1 1 1 3\n1 1 1 \xff 1 1 3\n")
    listing = tmp_path / "train_gestures.txt"
    assert _error_line(capsys, ["replay", "--file", str(skel)]) == f"{listing}:2: not UTF-8 text (byte 20)"
    listing.write_bytes(b"1 1 1 1 1 1 3\n")
    skel.write_bytes(SKELETON.encode() + b"0.1 \xfe" + SKELETON.encode())
    assert (
        _error_line(capsys, ["replay", "--file", str(skel)]) == f"{skel}:2: not UTF-8 text (byte {len(SKELETON) + 4})"
    )


def _model(tmp_path):
    import numpy as np

    return modelcard.write(
        tmp_path / "m", {"w": np.zeros(3)}, {"format": "gesturefsm-static-model", "version": 2, "classes": ["a"]}
    )


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("format", [], "card.json: format must be a string, got []"),
        ("version", "2", "card.json: version must be an integer, got '2'"),
        ("card_sha256", {"a": 1}, "card.json: card_sha256 must be a SHA-256 hex string, got {'a': 1}"),
        ("weights_sha256", 7, "card.json: weights_sha256 must be a SHA-256 hex string, got 7"),
    ],
)
def test_card_fields_are_type_checked_before_use(tmp_path, field, value, message):
    d = _model(tmp_path)
    card = json.loads((d / modelcard.CARD).read_text())
    card[field] = value
    (d / modelcard.CARD).write_text(json.dumps(card))
    assert modelcard.format_of(d) in ("gesturefsm-static-model", None)
    with pytest.raises(ConfigError) as e:
        modelcard.read(d, "gesturefsm-static-model", 2)
    assert str(e.value) == f"{d / modelcard.CARD}: {message}"


def test_a_card_whose_format_is_a_list_is_one_line_in_eval(tmp_path, capsys):
    d = _model(tmp_path)
    card = json.loads((d / modelcard.CARD).read_text())
    (d / modelcard.CARD).write_text(json.dumps({**card, "format": []}))
    line = _error_line(capsys, ["recognize", "--model", str(d), "--source", "synthetic"])
    assert line.endswith("card.json: format must be a string, got []"), line


@pytest.mark.parametrize("target", ["card.json", "weights.safetensors"])
def test_model_files_that_are_devices_or_fifos_are_refused(tmp_path, target):
    d = _model(tmp_path)
    (d / target).unlink()
    os.mkfifo(d / target)
    with pytest.raises(ConfigError, match=r"is a FIFO \(named pipe\), not a (JSON file|model)"):
        modelcard.read(d, "gesturefsm-static-model", 2)
