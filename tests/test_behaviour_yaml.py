"""Behaviour files: the shipped ones compile; mistakes are reported at their line."""

import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError
from gesturefsm.machine.behaviour import load_behaviour
from gesturefsm.robot.scene import load_scene
from conftest import at

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
HEAD = f"""version: 1
gestures: {ROOT}/gestures/thesis.yaml
initial: a
"""


def _load(tmp_path, body):
    path = tmp_path / "b.yaml"
    path.write_text(HEAD + body)
    return load_behaviour(path, load_scene(ROOT / "scenes" / "all_tasks.yaml"))


def test_shipped_behaviours_compile_and_start():
    b = load_behaviour(ROOT / "behaviours" / "thesis.yaml")
    assert set(b.all_states) >= {
        "live",
        "interactive/holding_box",
        "interactive/holding_socket",
        "interactive/clicking",
        "iterative",
        "playback/timeline/scrubbing",
        "playback/player/playing",
    }

    class Model:
        pass

    m = Model()
    b.build(m)
    assert m.state == "boot"  # the engine fires "start", running interactive's on_enter (tests/test_machine.py)
    assert (
        load_behaviour(ROOT / "examples" / "behaviours" / "pinch_and_clutch.yaml").settings["clutch"]
        == "left:open_hand"
    )


@pytest.mark.parametrize(
    "body, message",
    [
        (
            "states: [a, b]\ntransitions:\n  - {trigger: grap.onset, source: a, dest: b}\n",
            "b.yaml:6: transition 'grap.onset': unknown gesture 'grap'; did you mean 'grab'?",
        ),
        (
            "states: [a, b]\ntransitions:\n  - {trigger: grab.onset, source: a, dest: c}\n",
            "b.yaml:6: transition 'grab.onset': dest 'c' is not a state",
        ),
        (
            "states: [a, b]\ntransitions:\n  - {trigger: grab.onset, source: a, dest: b, actions: [atach]}\n",
            "b.yaml:6: transition 'grab.onset': unknown action 'atach'; did you mean 'attach'?",
        ),
        (
            "states: [a, b]\ntransitions:\n  - {trigger: grab.onset, source: a, dest: b, guard: 'near(chair)'}\n",
            "b.yaml:6: transition 'grab.onset': near: argument 'kind' must be one of any, box, drawer, button, got 'chair'",
        ),
        (
            "states: [a, b]\ntransitions:\n  - {trigger: swipe_left, source: a, dest: b, actions: ['step_move(sideways)']}\n",
            "b.yaml:6: transition 'swipe_left.onset': step_move: argument 'direction' must be one of left, right, up, down, forward, back",
        ),
        (
            "states: [a, b]\ntransitions:\n  - {trigger: point.hold:3, source: a, dest: b}\n",
            "b.yaml:6: transition 'point.hold:3': the gesture file emits hold events at 0.5, 1, 2 s, not 3 s",
        ),
        (
            "states: [a, b]\ntransitions:\n  - {trigger: unknown, source: a, dest: b, actions: [detach]}\n",
            "b.yaml:6: transition 'unknown.onset': unknown may only stop or observe; detach would act",
        ),
        (
            "states: [a, b, c]\ntransitions:\n  - {trigger: grab.onset, source: a, dest: b}\n",
            "b.yaml:4: state 'c' is never reached: no transition leads to it and it is not an initial state",
        ),
        ("states:\n  - name: a\n    children: [x, y]\n", "b.yaml:5: state 'a': has children but no initial state"),
        (
            "states: [a]\ntransitions:\n  - {trigger: 'grab.onset.now', source: a}\n",
            "b.yaml:6: transition: trigger 'grab.onset.now' is not of the form",
        ),
        (
            "states: [a]\ntransitions:\n  - {trigger: swipe_left, source: a, actions: ['switch_workspace(ceiling)']}\n",
            "b.yaml:6: transition 'swipe_left.onset': switch_workspace: unknown workspace 'ceiling'",
        ),
        ("states: [a]\nsettings: {clutch: fist}\n", "b.yaml:5: settings.clutch: 'fist' is not a gesture of"),
    ],
)
def test_mistakes_are_reported_at_their_line(tmp_path, body, message):
    with pytest.raises(ConfigError) as e:
        _load(tmp_path, body)
    assert str(e.value).startswith(at(tmp_path, message))


def test_missing_initial_state(tmp_path):
    path = tmp_path / "b.yaml"
    path.write_text(HEAD.replace("initial: a\n", "") + "states: [a]\n")
    with pytest.raises(ConfigError, match=r"b.yaml:1: behaviour: missing the initial state"):
        load_behaviour(path)
    path.write_text(HEAD.replace("initial: a", "initial: z") + "states: [a]\n")
    with pytest.raises(ConfigError, match=r"initial state 'z' is not declared \(states: a\)"):
        load_behaviour(path)


def test_check_and_diagram_commands(tmp_path, capsys):
    assert main(["check", str(ROOT / "behaviours" / "thesis.yaml")]) == 0
    out = tmp_path / "thesis.md"
    assert main(["diagram", str(ROOT / "behaviours" / "thesis.yaml"), "-o", str(out)]) == 0
    text = out.read_text()
    assert "stateDiagram-v2" in text and "interactive__holding_box" in text
    assert "right__grab__onset [near(box)]" in text
    svg = tmp_path / "thesis.svg"
    import shutil

    try:
        import graphviz  # noqa: F401

        have_graphviz = shutil.which("dot") is not None
    except ImportError:
        have_graphviz = False
    if have_graphviz:
        assert main(["diagram", str(ROOT / "behaviours" / "thesis.yaml"), "-o", str(svg)]) == 0 and svg.exists()
    else:  # no graphviz here: one line and exit 2, nothing written in its place
        out.unlink()
        capsys.readouterr()
        assert main(["diagram", str(ROOT / "behaviours" / "thesis.yaml"), "-o", str(svg)]) == 2
        assert capsys.readouterr().err.strip().splitlines() == [
            "--out: writing .svg needs graphviz (pip install graphviz, and its 'dot' program); "
            "-o NAME.md writes mermaid text without it"
        ]
        assert not svg.exists() and not out.exists()
    assert main(["diagram", str(ROOT / "behaviours" / "thesis.yaml"), "-o", str(tmp_path / "x.pdf")]) == 2
    assert "unknown diagram format '.pdf'" in capsys.readouterr().err
