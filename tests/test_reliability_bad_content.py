"""Every loader turns bad content into one clear line and exit 2, never a traceback."""

import io
import json
import zipfile

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError, DataError
from gesturefsm.hand.leapjs import load_leapjs
from gesturefsm.hand.recording import load_recording, save_recording
from gesturefsm.hand.scripts import load_script
from gesturefsm.hand.synthetic import SyntheticHand, Variability


def _error_line(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_a_non_utf8_yaml_file_is_a_clear_error(tmp_path, capsys):
    f = tmp_path / "g.yaml"
    f.write_bytes(b"version: 1\nstatic:\n  - name: caf\xe9\n")
    assert _error_line(capsys, ["check", str(f)]) == f"{f}:3: not UTF-8 text (byte 32)"


def test_a_nul_byte_in_yaml_is_a_clear_error(tmp_path, capsys):
    # yaml's ReaderError is raised when the loader is made, which used to be outside the try
    f = tmp_path / "g.yaml"
    f.write_bytes(b"version: 1\nstatic: []\x00\n")
    assert (
        _error_line(capsys, ["check", str(f)])
        == f"{f}:2: not valid YAML: character '\\x00' at position 21 is not allowed"
    )


def test_a_non_utf8_leapjs_file_is_a_clear_error(tmp_path, capsys):
    f = tmp_path / "r.json"
    f.write_bytes(b'{"data": [{"id": "\xff"}]}')
    assert _error_line(capsys, ["replay", "--file", str(f)]) == f"{f}: not UTF-8 text (byte 18)"


def test_a_folder_named_like_a_recording_is_a_clear_error(tmp_path):
    for name, load in (("r.npz", load_recording), ("r.json", load_leapjs)):
        (tmp_path / name).mkdir()
        with pytest.raises(DataError, match=f"{name}: is a folder"):
            load(tmp_path / name)


def _npz(tmp_path):
    frames = list(SyntheticHand([{"pose": "point", "hold": 0.3}], Variability.perfect(0)))
    return save_recording(tmp_path / "r.npz", frames, user="u", label="point"), frames


def _rewrite(path, **arrays):
    with np.load(path) as z:
        data = {k: z[k] for k in z.files}
    data.update(arrays)
    buf = io.BytesIO()
    np.savez_compressed(buf, **data)
    path.write_bytes(buf.getvalue())


def test_an_npz_header_that_is_a_list_is_a_clear_error(tmp_path):
    path, _ = _npz(tmp_path)
    _rewrite(path, header=np.frombuffer(b"[1, 2]", np.uint8))
    with pytest.raises(DataError, match="r.npz: header must be a JSON object, got a list"):
        load_recording(path)


def test_header_labels_as_a_string_is_an_error_not_characters(tmp_path):
    path, _ = _npz(tmp_path)
    with np.load(path) as z:
        header = json.loads(z["header"].tobytes())
    header["labels"] = "point"
    _rewrite(path, header=np.frombuffer(json.dumps(header).encode(), np.uint8))
    with pytest.raises(DataError, match="r.npz: header.labels must be a list of names, got 'point'"):
        load_recording(path)


def test_frame_independent_as_strings_is_an_error(tmp_path):
    path, frames = _npz(tmp_path)
    _rewrite(path, frame_independent=np.array(["False"] * len(frames)))
    with pytest.raises(DataError, match="r.npz: field frame_independent has type <U5, expected bool"):
        load_recording(path)


def test_a_truncated_member_in_a_valid_zip_is_a_clear_error_not_zlib(tmp_path, capsys):
    # what a SIGINT left behind: the zip's directory is whole, a member's data is not
    path, _ = _npz(tmp_path)
    raw = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo("joints.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    raw[start + 40 : start + info.compress_size - 10] = b"\x00" * (info.compress_size - 50)
    path.write_bytes(bytes(raw))
    line = _error_line(capsys, ["replay", "--file", str(path)])
    assert line.startswith(f"{path}: not a gesturefsm recording (truncated or not an .npz): ")


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("seed", "abc", "variability.seed must be a whole number, got 'abc'"),
        ("rate_hz", 0, "variability.rate_hz must be >= 1 and <= 1000, got 0"),
        ("rate_hz", -100, "variability.rate_hz must be >= 1 and <= 1000, got -100"),  # used to loop forever
        ("speed", 0, "variability.speed must be > 0 and <= 10, got 0"),
        ("noise_m", -1, "variability.noise_m must be >= 0 and <= 0.1, got -1"),
        ("side", "both", "variability.side must be left or right, got 'both'"),
    ],
)
def test_bad_script_variability_is_a_clear_error(tmp_path, capsys, field, value, message):
    f = tmp_path / "s.yaml"
    f.write_text(f"variability:\n  {field}: {json.dumps(value)}\nsteps:\n  - {{pose: point, hold: 0.5}}\n")
    with pytest.raises(ConfigError) as e:
        load_script(f)
    assert str(e.value) == f"{f}:2: {message}"
    assert _error_line(capsys, ["replay", "--script", str(f)]) == f"{f}:2: {message}"


def test_a_hand_id_of_1e999_is_read_not_an_overflow(tmp_path):
    f = tmp_path / "r.json"
    f.write_text('{"data": [{"id": 1e999, "timestamp": 1, "hands": [{"id": 1e999, "type": "right"}]}]}')
    frames, _ = load_leapjs(f)
    assert frames[0].id == 0 and frames[0].hands[0].id == -1


def test_leapjs_static_must_be_a_boolean(tmp_path):
    f = tmp_path / "r.json"
    f.write_text('{"static": "false", "data": []}')
    with pytest.raises(DataError, match="r.json: \"static\" must be true or false, got 'false'"):
        load_leapjs(f)
