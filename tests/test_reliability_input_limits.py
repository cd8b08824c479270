"""Limits wherever untrusted data enters, each a clear error naming the file and the limit."""

import io
import zipfile
from pathlib import Path

import numpy as np
import pytest

from gesturefsm import jsonio, yamlio
from gesturefsm.cli import main
from gesturefsm.errors import ConfigError, DataError
from gesturefsm.hand import recording
from gesturefsm.hand.leapjs import load_leapjs
from gesturefsm.hand.recording import load_recording, save_recording
from gesturefsm.hand.synthetic import SyntheticHand, Variability

ROOT = Path(__file__).resolve().parents[1]

BOMB = (
    """version: 1
description: &a0 [x, x, x, x, x, x, x, x, x]
"""
    + "".join(
        f"d{i}: &a{i} [*a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, "
        f"*a{i - 1}]\n"
        for i in range(1, 9)
    )
    + "static: *a8\n"
)


def _one_line_error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_yaml_alias_bomb_is_a_clear_error(tmp_path, capsys):
    f = tmp_path / "bomb.yaml"
    f.write_text(BOMB)
    line = _one_line_error(capsys, ["check", str(f)])
    assert line == f"{f}:7: aliases expand to more than 200000 nodes (limit)"


def test_too_many_aliases_are_a_clear_error(tmp_path):
    f = tmp_path / "many.yaml"
    f.write_text("a: &x 1\nb: [" + ", ".join(["*x"] * 1001) + "]\n")
    with pytest.raises(ConfigError, match=r"many.yaml:2: more than 1000 aliases \(limit\)"):
        yamlio.load_yaml(f)


def test_a_recursive_alias_is_a_clear_error(tmp_path):
    f = tmp_path / "loop.yaml"
    f.write_text("a: &x [1, *x]\n")
    with pytest.raises(ConfigError, match=r"loop.yaml:1: an alias refers to its own anchor"):
        yamlio.load_yaml(f)


@pytest.mark.parametrize("depth", [65, 5000])
def test_deep_yaml_nesting_is_a_clear_error(tmp_path, depth):
    f = tmp_path / "deep.yaml"
    f.write_text("a: " + "[" * depth + "]" * depth + "\n")
    with pytest.raises(ConfigError, match=r"deep.yaml(:1)?: nested deeper than 64 levels \(limit\)"):
        yamlio.load_yaml(f)


def test_a_scene_of_dev_zero_is_a_size_error_not_a_hang(tmp_path, capsys):
    beh = (ROOT / "behaviours" / "thesis.yaml").read_text()
    f = tmp_path / "b.yaml"
    lines = [ln for ln in beh.splitlines() if not ln.startswith(("scene:", "gestures:"))]
    f.write_text("scene: /dev/zero\n" + "\n".join(lines) + "\n")
    assert _one_line_error(capsys, ["check", str(f)]) == "/dev/zero: is a character device, not a YAML file"


def test_an_error_message_never_prints_an_expanded_tree(tmp_path):
    f = tmp_path / "g.yaml"
    f.write_text("version: 1\nbig: &a [" + ", ".join(["1"] * 500) + "]\nstatic: [{name: a, min_confidence: *a}]\n")
    with pytest.raises(ConfigError) as e:
        yamlio.Doc(yamlio.load_yaml(f)["static"][0], str(f), "gesture").number("min_confidence")
    assert str(e.value).endswith("gesture.min_confidence must be a number, got a list of 500 items")


def test_yaml_floats_without_a_dot_are_numbers():
    data = yamlio.loads("a: 1e-3\nb: 9e1\nc: -2E+2\nd: 10\ne: 1.5\nf: 1_000\n")
    assert data["a"] == 0.001 and data["b"] == 90.0 and data["c"] == -200.0
    assert isinstance(data["d"], int) and data["e"] == 1.5


def test_a_huge_json_file_is_refused_before_reading(tmp_path, monkeypatch):
    f = tmp_path / "big.json"
    f.write_text('{"data": [' + ",".join(['{"id": 1}'] * 2000) + "]}")
    monkeypatch.setattr(jsonio, "MAX_JSON_BYTES", 10_000)
    with pytest.raises(DataError, match=r"big.json: \d+ bytes is over the size limit of 10000"):
        jsonio.read_json(f)


@pytest.mark.parametrize(
    "text, message",
    [
        ("[" * 65 + "]" * 65, "JSON nested 65 deep (limit 64)"),
        ("[" * 100000 + "]" * 100000, "JSON nested 100000 deep (limit 64)"),
        ('{"data": [{"id": ' + "9" * 5000 + "}]}", "JSON: a number of 5000 digits (limit 64)"),
        ('{"data": [{"hands": [{"id": Infinity}]}]}', "JSON: Infinity is not a number JSON allows"),
    ],
)
def test_leapjs_json_limits_are_clear_errors(tmp_path, text, message):
    f = tmp_path / "r.json"
    f.write_text(text)
    with pytest.raises(DataError) as e:
        load_leapjs(f)
    assert str(e.value) == f"{f}: {message}"


def test_json_depth_skips_brackets_inside_strings():
    assert jsonio.depth_of(b'{"a": "[[[[\\"[[", "b": [[1]]}') == 3


def _npz_bytes(arrays: dict) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def test_an_npz_zip_bomb_is_refused_by_declared_sizes(tmp_path, monkeypatch):
    f = tmp_path / "bomb.npz"
    f.write_bytes(_npz_bytes({"frame_t": np.zeros(3_000_000)}))  # 24 MB of zeros in ~25 kB
    assert f.stat().st_size < 100_000
    monkeypatch.setattr(recording, "MAX_MEMBER_BYTES", 1 << 20)
    with pytest.raises(DataError, match=r"bomb.npz: member frame_t.npy declares 24000128 bytes \(limit 1048576\)"):
        load_recording(f)


def test_an_npy_header_that_declares_a_huge_shape_is_refused(tmp_path):
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": (10**12,)})
    f = tmp_path / "liar.npz"
    with zipfile.ZipFile(f, "w") as zf:
        zf.writestr("frame_t.npy", buf.getvalue() + b"\0" * 64)
    with pytest.raises(DataError, match=r"field frame_t declares shape \(1000000000000,\) \(8000000000000 bytes\)"):
        load_recording(f)


def test_too_many_frames_is_a_clear_error(tmp_path, monkeypatch):
    frames = list(SyntheticHand([{"pose": "point", "hold": 0.2}], Variability.perfect(0)))
    path = save_recording(tmp_path / "r.npz", frames, user="u")
    monkeypatch.setattr(recording, "MAX_FRAMES", 5)
    with pytest.raises(DataError, match=rf"r.npz: {len(frames)} frames is over the limit of 5"):
        load_recording(path)
