"""Calibrating the live gestures to a person from the dashboard's record page."""

import asyncio
import shutil


from dashboard_pilot import press

from gesturefsm.recognize.rules.thresholds import Threshold
from gesturefsm.ui.dashboard import Dashboard, demo


# mmhgr's poses named as the record page names them: a gesture, or none
AS_RECORDED = {
    "fist_moved": "grab-1",
    "five": "open_hand-1",
    "palm": "open_hand-2",
    "index": "point-1",
    "two": "victory-1",
    "heavy": "rock-1",
    "three": "none-1",
    "four": "none-2",
    "L": "none-3",
    "hang": "none-4",
    "C": "none-5",
    "up": "none-6",
    "down": "none-7",
    "palm_u": "none-8",
    "palm_m": "none-9",
    "ok": "none-10",
}


def _press_calibrate(record_dir, check) -> None:
    """Open the demo dashboard, press the record page's calibrate button, wait for its note,
    then ``await check(note, loop, before, pilot)`` (``before``: the live gesture file at the start)."""

    async def go():
        loop, source = demo()
        app = Dashboard(loop, source, record_dir=str(record_dir))
        try:
            async with app.run_test(size=(150, 45)) as pilot:
                await pilot.pause(0.6)
                before = loop.engine.behaviour.gestures.raw
                await press(pilot, "3")
                app.query_one("#calibrate-button").press()
                note = lambda: str(app.query_one("#cal-note").render())  # noqa: E731
                for _ in range(1200):  # a worker thread, then the loop between its ticks: however loaded
                    if note().startswith(("calibrated", "not calibrated")):
                        break
                    await pilot.pause(0.1)
                await check(note(), loop, before, pilot)
        finally:
            loop.stop()

    asyncio.run(go())


def test_the_record_pages_calibrate_button_applies_the_persons_thresholds_live(tmp_path, data_dir):
    me = tmp_path / "me"
    me.mkdir()
    for pose, name in AS_RECORDED.items():
        shutil.copy(data_dir / "mmhgr" / "user_15" / f"{pose}.json", me / f"{name}.json")

    async def check(note, loop, before, pilot):
        assert note.startswith("calibrated to me's 192 frames (grab 12, none 120, open_hand 24"), note
        assert "open.middle.on 0.8 -> " in note
        for _ in range(600):
            live = loop.engine.behaviour.gestures.raw
            if Threshold(("latches", "open", "middle", "on")).get(live) != 0.8:
                break
            await pilot.pause(0.1)
        moved = [th for th in Threshold.every(before) if th.get(live) != th.get(before)]
        assert Threshold(("latches", "open", "middle", "on")) in moved
        assert all(abs(th.get(live) - th.get(before)) <= 0.16 + 1e-9 for th in moved)

    _press_calibrate(tmp_path, check)


def test_calibrating_with_no_recordings_says_so_and_changes_nothing(tmp_path):
    async def check(note, loop, before, pilot):
        assert note == f"not calibrated: {tmp_path / 'me'}: not a directory", note
        assert loop.engine.behaviour.gestures.raw is before

    _press_calibrate(tmp_path, check)
