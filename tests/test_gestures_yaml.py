"""Gesture files: the shipped set loads, and mistakes are reported at their line."""

import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError
from gesturefsm.recognize.rules.gestureset import SHIPPED, load_gestures
from gesturefsm.yamlio import loads, strip_lines
from conftest import at


def _parse(text, tmp_path):
    path = tmp_path / "g.yaml"
    path.write_text(text)
    return load_gestures(path)


HEADER = """version: 1
latches:
  open:
    thumb: {on: 0.94, off: 0.85}
    index: {on: 0.8, off: 0.6}
    middle: {on: 0.8, off: 0.6}
    ring: {on: 0.8, off: 0.6}
    pinky: {on: 0.8, off: 0.6}
  touch:
    default: {on: 0.17, off: 0.23}
"""


def test_shipped_set_has_the_thesis_gestures_in_priority_order():
    gs = load_gestures()
    assert [g.name for g in gs.static] == [
        "italian",
        "spock",
        "respectful",
        "pinch",
        "rock",
        "victory",
        "thumbs_up",
        "point",
        "grab",
        "open_hand",
    ]
    assert {d.name for d in gs.dynamic} == {
        "swipe_left",
        "swipe_right",
        "swipe_up",
        "swipe_down",
        "swipe_forward",
        "swipe_back",
        "touch",
        "pin",
        "circle_cw",
        "circle_ccw",
    }
    assert [v.name for v in gs.values] == ["pinch_value"]
    # open/closed of one finger share one latch; grab and open_hand use the same five
    grab = next(g for g in gs.static if g.name == "grab")
    open_hand = next(g for g in gs.static if g.name == "open_hand")
    assert {j for j, _ in grab.literals} <= {j for j, _ in open_hand.literals}


def test_on_and_off_are_numbers_not_yaml_booleans():
    assert strip_lines(loads("a: {on: 1, off: 2, yes: 3}")) == {"a": {"on": 1, "off": 2, "yes": 3}}


@pytest.mark.parametrize(
    "body, message",
    [
        ("static:\n  - name: fist\n    closed: [thumb, indx]\n", "g.yaml:12: gesture 'fist': unknown finger 'indx'"),
        (
            "static:\n  - name: up\n    when:\n      - {feature: dir.thumb.distal.yy, above: 0.5}\n",
            "g.yaml:14: gesture 'up' condition: unknown feature 'dir.thumb.distal.yy'; did you mean 'dir.thumb.distal.y'?",
        ),
        (
            "static:\n  - name: up\n    when:\n      - {feature: palm.y, above: 0.1, off: 0.2}\n",
            "g.yaml:14: gesture 'up' condition: on 0.1 is below off 0.2; a rising condition needs on >= off",
        ),
        (
            "static:\n  - name: k\n    touch: [thumb_toe]\n",
            "g.yaml:12: gesture 'k': unknown fingertip pair 'thumb_toe'",
        ),
        (
            "static:\n  - name: k\n    open: index\n    hold: soon\n",
            "g.yaml:14: gesture 'k'.hold must be a number, got 'soon'",
        ),
        (
            "static:\n  - name: k\n    opn: [index]\n",
            "g.yaml:13: gesture 'k': unknown field 'opn'; did you mean 'open'?",
        ),
        ("static:\n  - {name: k, open: index}\n  - {name: k, open: ring}\n", "g.yaml:13: gesture 'k': declared twice"),
        ("static:\n  - {name: none, open: index}\n", "g.yaml:12: gesture 'none': the name is reserved"),
        (
            "dynamic:\n  - {name: s, kind: swip}\n",
            "g.yaml:12: gesture 's': unknown dynamic gesture kind 'swip'; did you mean 'swipe'?",
        ),
        (
            "dynamic:\n  - {name: s, kind: swipe, axis: w}\n",
            "g.yaml:12: gesture 's'.axis must be one of x, -x, y, -y, z, -z, got 'w'",
        ),
        (
            "dynamic:\n  - {name: t, kind: touch, pose: point}\n",
            "g.yaml:12: gesture 't': pose 'point' is not a static gesture of this file",
        ),
        ("static:\n  - {name: k, open: index\n", "g.yaml:13: not valid YAML"),
    ],
)
def test_mistakes_are_reported_at_their_line(tmp_path, body, message):
    with pytest.raises(ConfigError) as e:
        _parse(HEADER + body, tmp_path)
    assert str(e.value).startswith(at(tmp_path, message))


def test_a_section_that_is_not_a_mapping_is_named_at_its_own_line(tmp_path):
    with pytest.raises(ConfigError) as e:
        _parse("version: 1\nlatches: 5\n", tmp_path)
    assert str(e.value) == at(tmp_path, "g.yaml:2: gesture file.latches must be a mapping, got int")


def test_falling_thresholds_must_be_ordered_too(tmp_path):
    with pytest.raises(ConfigError, match=r"g.yaml:10: latches.touch.default: on 0.3 is above off 0.2"):
        _parse(HEADER.replace("{on: 0.17, off: 0.23}", "{on: 0.3, off: 0.2}"), tmp_path)


def test_check_command(tmp_path, capsys):
    assert main(["check", str(SHIPPED)]) == 0
    assert "ok (gestures)" in capsys.readouterr().out
    bad = tmp_path / "bad.yaml"
    bad.write_text(HEADER + "static:\n  - name: fist\n    closed: [thumb, indx]\n")
    assert main(["check", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"{bad}:12: gesture 'fist': unknown finger 'indx' (fingers: thumb, index, middle, ring, pinky)"
    other = tmp_path / "other.yaml"
    other.write_text("hello: world\n")
    assert main(["check", str(other)]) == 2
    assert "not a file gesturefsm knows" in capsys.readouterr().err


def test_a_condition_kind_of_ones_own_is_one_function_and_its_entry_point(tmp_path, monkeypatch):
    from plugin_dists import write_plugin

    from gesturefsm.recognize.rules import conditions

    # "raised: 0.25": the palm at least 25 cm above the sensor (off again under 22 cm)
    source = (
        "from gesturefsm.recognize.rules.conditions import Latch\n\n\n"
        "def raised(g, key, defaults):\n"
        "    height = g.number(key, min=0.0, max=1.0)\n"
        '    return [(Latch("palm.y", True, height, height - 0.03), True)]\n'
    )
    site = write_plugin(
        tmp_path / "site",
        "my-conditions",
        {"gesturefsm.conditions": {"raised": "my_conditions:raised"}},
        {"my_conditions.py": source},
    )
    monkeypatch.syspath_prepend(str(site))
    conditions.CONDITIONS.reload()  # as a new process would find it installed
    try:
        gs = _parse(HEADER + "static:\n  - name: high_five\n    open: [index, middle]\n    raised: 0.25\n", tmp_path)
        palm = [lt for lt in gs.latches if lt.feature == "palm.y"]
        assert [(lt.above, lt.on, round(lt.off, 6)) for lt in palm] == [(True, 0.25, 0.22)]
        with pytest.raises(ConfigError, match="no conditions \\(use open, closed, touch, apart, when or raised\\)"):
            _parse(HEADER + "static:\n  - name: nothing\n", tmp_path)
    finally:
        monkeypatch.undo()
        conditions.CONDITIONS.reload()
