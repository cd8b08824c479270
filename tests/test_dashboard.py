"""The dashboard as an operator uses it: keys change what the live loop does, pages show it."""

import asyncio
from pathlib import Path

import numpy as np

from gesturefsm.hand.recording import load_recording
from gesturefsm.recognize.rules.gestureset import load_gestures
from gesturefsm.ui.dashboard import Dashboard, build, demo
from gesturefsm.ui.panels import gesture_bars, hand_view, joint_bars, playback_bar

from dashboard_pilot import focus, overflowing, press, run_dashboard, still_hand, until

ROOT = Path(__file__).resolve().parents[1]


_run = run_dashboard


def _text(app, selector):
    return str(app.query_one(selector).render())


def test_the_demo_runs_at_sensor_rate_and_says_its_source():
    async def script(app, pilot, loop):
        # rates are bench/dashboard.py's to measure; here: the loop runs and the panels follow it
        assert await until(
            pilot, lambda: loop.snapshot is not None and loop.snapshot.tick.t > 0.5 and app.refreshes >= 3
        )
        assert app.sub_title == "source: synthetic hand (demo operator)"
        assert "interactive" in _text(app, "#state")
        assert "path demo stopped" in _text(app, "#playback")

    _run(script)


def test_estop_key_stops_and_reset_resumes():
    async def script(app, pilot, loop):
        await press(pilot, "e")
        assert await until(pilot, lambda: loop.snapshot.tick.state == "estop")
        assert await until(pilot, lambda: "E-STOP" in _text(app, "#safety"))
        await press(pilot, "m")  # nothing else moves it while stopped
        t = loop.snapshot.tick.t
        assert await until(pilot, lambda: loop.snapshot.tick.t > t + 0.3)  # the loop took the key and ran on
        assert loop.snapshot.tick.state == "estop"
        await press(pilot, "r")
        assert await until(pilot, lambda: loop.snapshot.tick.state == "interactive/free")

    _run(script)


def test_typing_an_e_in_a_field_types_it_and_ctrl_e_still_stops():
    async def script(app, pilot, loop):
        await press(pilot, "3")
        assert await focus(pilot, "#rec-label")  # a field takes keys once you are in it
        await press(pilot, *"wave1")
        assert await until(pilot, lambda: app.query_one("#rec-label").value == "wave1")  # the digit typed
        assert app.query_one("TabbedContent").active == "record"
        assert loop.snapshot.tick.state != "estop"
        await press(pilot, "ctrl+e")
        assert await until(pilot, lambda: loop.snapshot.tick.state == "estop")

    _run(script)


def test_mode_key_switches_mode_and_the_playback_bar_plays_and_scrubs():
    async def script(app, pilot, loop):
        await press(pilot, "m")
        assert await until(pilot, lambda: loop.snapshot.tick.state == "iterative")
        await press(pilot, "m")
        assert await until(pilot, lambda: loop.snapshot.tick.state.startswith("playback"))
        await press(pilot, "p")  # pinch by key: play
        assert await until(pilot, lambda: loop.snapshot.playback.playing and loop.snapshot.playback.requested > 0)
        assert await until(pilot, lambda: "playing" in _text(app, "#playback"))
        await press(pilot, "p")  # and stop
        assert await until(pilot, lambda: not loop.snapshot.playback.playing)
        before = loop.snapshot.playback.requested
        await press(pilot, "right_square_bracket")  # scrub forward by keys
        assert await until(pilot, lambda: loop.snapshot.playback.requested > before)
        assert not loop.snapshot.playback.playing

    _run(script, make=still_hand)


def test_a_slider_changes_a_threshold_live_and_saves_it(tmp_path):
    async def script(app, pilot, loop):
        await press(pilot, "2")
        assert await until(pilot, lambda: getattr(app.focused, "setting", None) is not None)
        slider = app.focused
        assert slider.setting.label == "min_confidence"
        before = loop.engine.recognizer.min_confidence
        await press(pilot, "right", "right")
        assert await until(pilot, lambda: loop.engine.recognizer.min_confidence == round(before + 0.02, 4))
        assert await until(pilot, lambda: "min_confidence = " in _text(app, "#config-note"))
        await press(pilot, "ctrl+s")
        assert await until(pilot, lambda: (tmp_path / "mapping.yaml").exists())
        saved = load_gestures(tmp_path / "gestures.yaml")
        assert saved.min_confidence == round(before + 0.02, 4)
        assert (tmp_path / "mapping.yaml").read_text().count("workspace: table") == 1

    _run(script, settings_dir=str(tmp_path))


def test_recording_a_sample_into_a_dataset_folder(tmp_path):
    async def script(app, pilot, loop):
        await press(pilot, "3")
        assert await focus(pilot, "#rec-label")
        await press(pilot, *"wave")
        app.query_one("#rec-seconds").value = "0.5"
        app.query_one("#record-button").press()
        path = tmp_path / "me" / "wave-1.npz"
        for _ in range(600):  # 0.5 s of the loop's time, however loaded the machine
            if path.exists() and any("->" in m for m in loop.messages):
                break
            await pilot.pause(0.1)
        assert path.exists(), list(loop.messages)
        frames, meta = load_recording(path)
        assert meta["label"] == "wave" and 40 <= len(frames) <= 60
        assert await until(pilot, lambda: f"-> {path}" in _text(app, "#rec-note"))  # at the next refresh
        app.query_one("#rec-label").value = "not a label!"
        app.query_one("#record-button").press()
        assert await until(pilot, lambda: "not recording: 'not a label!' is not a label" in _text(app, "#rec-note"))

    _run(script, record_dir=str(tmp_path))


def test_a_confusion_matrix_from_the_app(data_dir):
    async def script(app, pilot, loop):
        await press(pilot, "4")
        app.query_one("#eval-dir").value = str(data_dir / "mmhgr")
        app.query_one("#eval-labels").value = str(ROOT / "examples" / "labels" / "mmhgr.yaml")
        app.query_one("#eval-button").press()
        for _ in range(600):  # a worker thread: wait for it, however loaded
            await pilot.pause(0.2)
            if app.last_report:
                break
        assert "recall" in app.last_report and "accuracy" in app.last_report, app.last_report

    _run(script)


def test_help_screen_opens_and_closes():
    async def script(app, pilot, loop):
        await press(pilot, "question_mark")
        assert await until(pilot, lambda: type(app.screen).__name__ == "HelpScreen")
        assert "E-STOP: always" in str(app.screen.query_one("#help").render())
        await press(pilot, "escape")
        assert await until(pilot, lambda: type(app.screen).__name__ != "HelpScreen")

    _run(script)


def test_a_bad_file_or_a_missing_device_is_a_message_in_the_app(tmp_path):
    bad = tmp_path / "broken.json"
    bad.write_text('{"frames": 3, "data": [')
    loop, what, problem = build("replay", str(bad))
    assert loop is None and problem.startswith(f"cannot start: {bad}:1: not valid JSON")
    _, _, leap_problem = build("leap")
    assert "the live Leap source needs Ultraleap's Python bindings" in leap_problem

    async def go():
        app = Dashboard(None, what, problem=problem)
        async with app.run_test(size=(120, 30)) as pilot:
            assert await until(pilot, lambda: "not valid JSON" in str(app.query_one("#problem").render()))
            await press(pilot, "e", "2", "q")  # keys do nothing harmful without a loop

    asyncio.run(go())


def test_panels_render_plain_text():
    assert "no hand" in hand_view({})
    bars = joint_bars(np.zeros(7), -np.ones(7), np.ones(7))
    assert bars.count("\n") == 6 and "j7" in bars
    assert (
        gesture_bars({"grab": True, "point": False}, {"grab": 0.75, "point": 0.25}, width=4)
        == "# grab         ###. 0.75\n. point        #... 0.25"
    )
    assert playback_bar(0.5, 0.25, 1.0, width=9) == "[--T=R----]"
    assert playback_bar(1.0, 1.0, 1.0, width=5) == "[----X]"


def test_the_demo_operator_finishes_every_task_and_the_panel_shows_the_spotted_gesture():
    async def go():
        loop, source = demo(seconds=40.0, realtime=False)
        app = Dashboard(loop, source, stable=True)
        try:
            async with app.run_test(size=(150, 45)) as pilot:
                assert await until(pilot, lambda: loop.done, timeout_s=600)
                assert loop.error is None and loop.operator.done
                assert any("released box_a" in e for e in loop.events)
                assert any("clicked button_1" in e for e in loop.events)
                assert await until(pilot, lambda: "dynamic  pin (p 1.00)" in _text(app, "#gesture"))
        finally:
            loop.stop()

    asyncio.run(go())


def test_recordings_take_the_next_free_repetition_of_their_label_and_variant(tmp_path):
    from gesturefsm.ui.live import next_rep

    (tmp_path / "me").mkdir()
    for name in ("wave-1", "wave-3", "swipe#palm-2", "swipe-5"):
        (tmp_path / "me" / f"{name}.npz").write_bytes(b"")
    assert next_rep(tmp_path, "me", "wave") == 4
    assert next_rep(tmp_path, "me", "swipe#palm") == 3  # a variant counts on its own
    assert next_rep(tmp_path, "me", "swipe") == 6
    assert next_rep(tmp_path, "me", "swipe#index") == 1
    assert next_rep(tmp_path, "nobody", "wave") == 1


PAGES = {"1": "main", "2": "configure", "3": "record", "4": "evaluate"}


def test_every_page_key_works_from_every_page():
    async def script(app, pilot, loop):
        tabs = app.query_one("TabbedContent")
        for start in PAGES:
            for key, page in PAGES.items():
                await press(pilot, start)
                await press(pilot, key)
                assert await until(pilot, lambda page=page: tabs.active == page), f"{start} then {key}"

    _run(script)


def test_inside_a_text_field_digits_type_and_f_keys_or_escape_leave():
    async def script(app, pilot, loop):
        tabs = app.query_one("TabbedContent")
        await press(pilot, "3")
        assert await focus(pilot, "#rec-user")
        await press(pilot, "end", "0", "1")
        assert await until(pilot, lambda: app.query_one("#rec-user").value == "me01")
        assert tabs.active == "record"
        await press(pilot, "f1")  # F1-F4 switch pages from inside a field
        assert await until(pilot, lambda: tabs.active == "main")
        await press(pilot, "3")
        assert await focus(pilot, "#rec-user")
        await press(pilot, "escape", "2")  # escape leaves the field, 2 is a page again
        assert await until(pilot, lambda: tabs.active == "configure")

    _run(script)


def test_up_and_down_move_between_settings():
    async def script(app, pilot, loop):
        await press(pilot, "2")
        assert await until(pilot, lambda: getattr(app.focused, "id", None) == "setting-0")
        await press(pilot, "down", "down")
        assert await until(pilot, lambda: getattr(app.focused, "id", None) == "setting-2")
        await press(pilot, "up")
        assert await until(pilot, lambda: getattr(app.focused, "id", None) == "setting-1")

    _run(script)


def test_e_stop_is_red_on_the_main_page():
    async def script(app, pilot, loop):
        def spans():
            text = app.query_one("#safety").render()
            return [(text.plain[sp.start : sp.end], str(sp.style)) for sp in text.spans]

        def red():
            return any(t == " E-STOP " and "on ansi_red" in style and "bold" in style for t, style in spans())

        await press(pilot, "e")
        assert await until(pilot, lambda: loop.snapshot.tick.safety.get("estop"))
        assert await until(pilot, red), spans()  # at the panel's next refresh

    _run(script)


def test_nothing_on_the_main_page_is_clipped_at_150x45_or_120x40():
    for size in ((150, 45), (120, 40)):

        async def script(app, pilot, loop):
            assert await until(pilot, lambda: app.refreshes > 3 and "grab" in str(app.query_one("#gesture").render()))
            assert overflowing(app) == []
            gestures = str(app.query_one("#gesture").render())
            assert "open_hand" in gestures and "grab" in gestures  # the demo's two are always shown

        _run(script, size=size)


def test_the_event_log_reads_special_gestures_as_states():
    from gesturefsm.recognize.events import GestureEvent
    from gesturefsm.ui.panels import event_line

    assert event_line(GestureEvent("onset", "unknown", 3.14159, "right")) == "   3.14 right now    unknown"
    assert event_line(GestureEvent("hold", "grab", 12.5, "left", 1.0)) == "  12.50 left  hold   grab 1.0 s"


def test_a_scenario_shows_its_criteria_live_and_its_result_at_the_end():
    def make():
        loop, what, problem = build(scenario=str(ROOT / "examples" / "button.yaml"), realtime=False)
        assert problem is None
        return loop, what

    async def script(app, pilot, loop):
        assert await until(pilot, lambda: loop.snapshot is not None and loop.snapshot.criteria)
        assert await until(pilot, lambda: "clicks(button=button_2, count=1)" in _text(app, "#state"))
        assert await until(pilot, lambda: loop.snapshot.result is not None, timeout_s=300)
        assert loop.snapshot.result == "PASS" and all(o.ok for o in loop.snapshot.criteria)
        assert await until(pilot, lambda: "criteria PASS" in _text(app, "#state"))

    _run(script, make=make)
