"""What a user sees when the dashboard cannot start, types into its fields, or runs in 120x40."""

import asyncio
import os
import pty
import re
import select
import subprocess
import sys
import time
from pathlib import Path

from dashboard_pilot import overflowing, press, run_dashboard, still_hand, type_text, until

from gesturefsm.cli import main
from gesturefsm.ui.dashboard import Dashboard, build
from gesturefsm.ui.panels import hand_view

ROOT = Path(__file__).resolve().parents[1]


def _problem_on_screen(what: str, problem: str) -> tuple[str, int]:
    """The problem panel's text and its height in rows, as the app shows it."""

    async def go():
        app = Dashboard(None, what, problem=problem)
        async with app.run_test(size=(120, 40)) as pilot:
            await pilot.pause()
            panel = app.query_one("#problem")
            return str(panel.render()), panel.content_region.height

    return asyncio.run(go())


def test_a_source_that_cannot_start_says_why_in_the_app_not_an_empty_box(tmp_path):
    _, what, problem = build("webcam:7")  # no camera there on any test machine
    assert problem.startswith("cannot start: no camera at index 7 (OpenCV could not open it)"), problem
    text, rows = _problem_on_screen(what, problem)
    assert text.startswith("source: webcam 7\n\ncannot start: no camera at index 7")
    assert text.endswith("Nothing is running; q quits (exit code 2).")
    assert rows >= text.count("\n") + 1  # every line of it on the screen


def test_a_behaviour_given_as_the_file_to_replay_says_which_flag_it_needs(tmp_path):
    mine = tmp_path / "my_beh.yaml"
    mine.write_text("version: 1\n")
    loop, what, problem = build("replay", str(mine))
    assert loop is None
    assert problem == (
        f"cannot start: {mine}: --file takes a recording (.npz, .json, SHREC'17 .txt) or a video; "
        "a behaviour goes with --behaviour FILE, a scenario with --scenario FILE"
    )
    text, rows = _problem_on_screen(what, problem)
    assert "a behaviour goes with --behaviour FILE" in text and rows >= text.count("\n") + 1


def _terminal_run(args: list[str], until_text: str, timeout_s: float = 120.0) -> tuple[int, str]:
    """``gesturefsm ARGS`` in a pseudo-terminal (120x40): wait for ``until_text`` on the screen,
    press q, and return the exit code and what the terminal showed (textual draws on stderr,
    where the CLI's own line comes after the app)."""
    master, slave = pty.openpty()
    os.set_blocking(master, False)
    import fcntl
    import struct
    import termios

    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))
    env = {**os.environ, "TERM": "xterm-256color", "COLUMNS": "120", "LINES": "40"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "gesturefsm.cli", *args],
        stdin=slave,
        stdout=slave,
        stderr=slave,
        env=env,
        cwd=ROOT,
    )
    os.close(slave)
    screen, deadline, pressed = b"", time.monotonic() + timeout_s, False
    try:
        while proc.poll() is None and time.monotonic() < deadline:
            if select.select([master], [], [], 0.2)[0]:
                try:
                    screen += os.read(master, 65536)
                except OSError:
                    break
            plain = re.sub(rb"\x1b\[[0-9;?<>=]*[A-Za-z]|\x1b[()][0-9A-Za-z]|\x1b\][^\x07]*\x07", b"", screen)
            if not pressed and until_text.encode() in plain:
                os.write(master, b"q")
                pressed = True
        code = proc.wait(timeout=30)
        while select.select([master], [], [], 0.2)[0]:  # what it printed after the app
            try:
                screen += os.read(master, 65536)
            except OSError:
                break
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    plain = re.sub(rb"\x1b\[[0-9;?<>=]*[A-Za-z]|\x1b[()][0-9A-Za-z]|\x1b\][^\x07]*\x07", b"", screen)
    return code, plain.decode(errors="replace")


def test_the_cli_shows_the_problem_then_exits_2_on_q():
    code, screen = _terminal_run(["dashboard", "--source", "webcam:7"], "Nothing is running")
    assert code == 2
    shown, _, after = screen.partition("Nothing is running")
    assert "no camera at index 7 (OpenCV could not open it)" in shown  # on the screen, before q
    assert "dashboard: cannot start: no camera at index 7" in after  # and said again after it


def test_an_unknown_scenario_is_one_line_without_a_stray_semicolon(capsys):
    assert main(["dashboard", "--scenario", "nope"]) == 2
    assert capsys.readouterr().err == (
        "nope: no such scenario file or shipped example (shipped: button, button_learned_pin, drawer, "
        "pick_place; gesturefsm examples describes them)\n"
    )


_run = run_dashboard


def test_text_typed_into_a_field_after_tab_stays_in_the_field():
    async def script(app, pilot, loop):
        await press(pilot, "3")
        assert await until(pilot, lambda: app.query_one("TabbedContent").active == "record")
        await press(pilot, "tab", "tab", "tab")  # the record page's third field: the label
        assert await until(pilot, lambda: app.focused is app.query_one("#rec-label"))
        state = loop.snapshot.tick.state
        await type_text(pilot, "key estop key reset mode mode")
        assert await until(pilot, lambda: app.query_one("#rec-label").value == "key estop key reset mode mode")
        t = loop.snapshot.tick.t
        assert await until(pilot, lambda: loop.snapshot.tick.t > t + 0.3)  # the loop ran on past the keys
        assert loop.snapshot.tick.state == state and not loop.snapshot.tick.safety.get("estop")
        assert not [e for e in loop.events if " key " in e], list(loop.events)  # no command reached the loop

    _run(script, make=still_hand)  # no operator: only keys could change the state


def test_the_first_tab_goes_into_the_pages_first_field_not_the_tab_strip():
    async def script(app, pilot, loop):
        await press(pilot, "3")
        assert await until(pilot, lambda: app.query_one("TabbedContent").active == "record")
        await press(pilot, "tab")
        assert await until(pilot, lambda: app.focused is app.query_one("#rec-dir"))

    _run(script)


def test_a_hand_beyond_the_box_is_drawn_on_its_border():
    import numpy as np

    from gesturefsm.hand.features import FEATURE_INDEX, FEATURE_NAMES

    v = np.zeros(len(FEATURE_NAMES))
    v[FEATURE_INDEX["palm.x"]], v[FEATURE_INDEX["palm.y"]] = -0.4, 0.1  # far left, near the sensor
    view = hand_view({"right": v}, width=20, height=7)
    rows = view.splitlines()
    assert rows[3][0] == "O" and rows[-1] == "  palm height 10.0 cm, at the edge"


def test_the_demos_hand_panel_shows_the_palm_whenever_a_hand_is_seen():
    async def script(app, pilot, loop):
        seen = []
        for _ in range(40):
            await asyncio.sleep(0.1)
            text = str(app.query_one("#hand").render())
            if "no hand" not in text:
                seen.append(any(m in "\n".join(text.splitlines()[1:-1]) for m in "Oo."))
        assert seen and all(seen)

    _run(script)


def test_a_scenario_at_120x40_fits_its_panels_without_wrapping():
    def make():
        loop, what, problem = build(scenario=str(ROOT / "examples" / "button.yaml"), realtime=False)
        return loop, what

    async def script(app, pilot, loop):
        assert await until(
            pilot, lambda: loop.snapshot.criteria and "criteria" in str(app.query_one("#state").render())
        )
        assert overflowing(app) == []
        state = str(app.query_one("#state").render())
        assert "clicks(button=button_2, count=…" in state, state  # cut where the panel ends, not wrapped

    _run(script, size=(120, 40), make=make)
