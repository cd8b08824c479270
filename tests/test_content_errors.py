"""A loader's net: what bad content makes Python raise is the user's error naming the file; our bugs stay bugs."""

import json
import zlib

import pytest
import yaml

from gesturefsm.errors import ConfigError, DataError, content_errors


@content_errors()
def read_settings(path, parse=json.loads):
    """A loader as the package writes them: read, then parse; the content is the user's."""
    with open(path, "rb") as fh:
        return parse(fh.read())


@pytest.mark.parametrize(
    "raw, parse, message",
    [
        (b"\xff\xfe not text", lambda b: b.decode(), "cannot read it: UnicodeDecodeError: 'utf-8' codec can't decode"),
        (b'{"a": 1', json.loads, "cannot read it: JSONDecodeError: Expecting ',' delimiter"),
        (b"a: [1", yaml.safe_load, "cannot read it: ParserError: while parsing a flow sequence"),
        (b"not zlib", zlib.decompress, "cannot read it: error: Error -3 while decompressing data"),
        (b"1e999999", lambda b: int(float(b)), "cannot read it: OverflowError: cannot convert float infinity"),
    ],
)
def test_content_python_cannot_read_is_one_line_naming_the_file(tmp_path, raw, parse, message):
    f = tmp_path / "settings.json"
    f.write_bytes(raw)
    with pytest.raises(ConfigError) as e:
        read_settings(f, parse)
    assert str(e.value).startswith(f"{f}: {message}")


def test_a_file_that_cannot_be_opened_says_why(tmp_path):
    with pytest.raises(ConfigError) as e:
        read_settings(tmp_path)  # a folder
    assert str(e.value) == f"{tmp_path}: cannot read: Is a directory"


@pytest.mark.parametrize(
    "bug, kind",
    [
        (lambda b: dict(enumerate(json.loads(b)))["missing"], KeyError),
        (lambda b: json.loads(b) + 1, TypeError),
        (lambda b: json.loads(b).items(), AttributeError),
        (lambda b: json.loads(b)[5], IndexError),
    ],
)
def test_a_loader_that_did_not_check_its_content_fails_as_the_bug_it_is(tmp_path, bug, kind):
    f = tmp_path / "settings.json"
    f.write_text("[1, 2]")
    with pytest.raises(kind):  # a traceback to the loader, not a user error hiding it
        read_settings(f, bug)


def test_our_own_errors_pass_through_unchanged(tmp_path):
    @content_errors(DataError, file_arg=1)
    def parse(text, file):
        raise DataError("frames: must be a list", file, 3)

    with pytest.raises(DataError) as e:
        parse("{}", "rec.json")
    assert str(e.value) == "rec.json:3: frames: must be a list"


def test_a_yaml_merge_key_may_be_overridden_but_a_key_given_twice_is_refused(tmp_path):
    from gesturefsm.yamlio import load_yaml, strip_lines

    f = tmp_path / "m.yaml"
    f.write_text("defaults: &d {speed: 0.1, hold: 1.0}\nfast:\n  <<: *d\n  speed: 0.3\n")
    assert strip_lines(load_yaml(f))["fast"] == {"speed": 0.3, "hold": 1.0}  # YAML's merge: the key given wins
    f.write_text("fast:\n  speed: 0.1\n  speed: 0.3\n")
    with pytest.raises(ConfigError, match=r"m.yaml:3: duplicate key 'speed'"):
        load_yaml(f)
