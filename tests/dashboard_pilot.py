"""Driving the dashboard in its tests: keys as a terminal sends them, and waits on what they do.

``Pilot.press`` waits after every key until the process is idle (at most a second, twice); a
dashboard's live loop keeps the process busy, so each key would cost two seconds of waiting
for nothing. :func:`press` posts the same key events a terminal's driver posts (the key and
its character, to the app) and waits until the screen has taken each (``Pilot.pause(0)``);
a test then waits, by :func:`until`, for what the key does to the loop.
"""

from __future__ import annotations

import asyncio

from textual import events

CHARACTERS = {"space": " ", "tab": "\t", "question_mark": "?", "left_square_bracket": "[", "right_square_bracket": "]"}


async def press(pilot, *keys: str) -> None:
    """Send ``keys`` (textual's names: ``e``, ``ctrl+e``, ``tab``, ``space``) to the app in order,
    each taken before the next: the app takes a key, then hands it to the focused widget."""
    for key in keys:
        char = key if len(key) == 1 else CHARACTERS.get(key)
        pilot.app.post_message(events.Key(key, char))
        for _ in range(2):  # the app's queue, then the widget's it handed the key to
            await pilot.pause(0)


async def type_text(pilot, text: str) -> None:
    """Type ``text`` as keys (a space is the ``space`` key)."""
    await press(pilot, *("space" if c == " " else c for c in text))


async def until(pilot, condition, timeout_s: float = 60.0) -> bool:
    """Wait for ``condition()`` (the loop acts between its ticks; a loaded machine ticks late).
    The app runs while this sleeps."""
    for _ in range(int(timeout_s / 0.05)):
        if condition():
            return True
        await asyncio.sleep(0.05)
    return condition()


async def focus(pilot, selector: str) -> bool:
    """Put the focus in the widget at ``selector`` (as a click into a field does), wait for it,
    and let the screen refresh (a field selects its text once it has the focus)."""
    widget = pilot.app.query_one(selector)

    def took() -> bool:
        if pilot.app.focused is not widget:
            widget.focus()  # again: a page just shown takes it once it is on the screen
        return pilot.app.focused is widget

    ok = await until(pilot, took)
    await pilot.pause()
    return ok


def overflowing(app) -> list[str]:
    """The main page's panels whose text has more lines than rows or a line wider than the panel
    (each line is one row: panels do not wrap), as ``"id: N lines in R rows, W wide"``."""
    out = []
    for pid in (*app.MAIN_PAGE, app.MAIN_BAR):
        w = app.query_one("#" + pid)
        lines = str(w.render()).splitlines()
        box = w.content_region
        if len(lines) > box.height or max([len(x) for x in lines] or [0]) > box.width:
            out.append(f"{pid}: {len(lines)} lines in {box.height} rows, {box.width} wide")
    return out


def run_dashboard(script, size=(150, 45), make=None, **kw):
    """Run ``await script(app, pilot, loop)`` in a headless dashboard of ``size`` once the loop has
    ticked; ``make()`` gives (loop, source), the demo's by default; ``kw`` go to the app."""
    from gesturefsm.ui.dashboard import Dashboard, demo

    async def go():
        loop, source = (make or demo)()
        app = Dashboard(loop, source, **kw)
        try:
            async with app.run_test(size=size) as pilot:
                assert await until(pilot, lambda: loop.snapshot is not None)
                return await script(app, pilot, loop)
        finally:
            loop.stop()

    return asyncio.run(go())


def still_hand():
    """(loop, source): the all-tasks scene and thesis behaviours with a hand held open and
    still, and no operator: nothing but keys changes the machine's state."""
    from gesturefsm import shipped
    from gesturefsm.hand.recording import FrameClock
    from gesturefsm.hand.synthetic import SyntheticHand, Variability
    from gesturefsm.machine.behaviour import load_behaviour
    from gesturefsm.machine.engine import Engine
    from gesturefsm.robot.scene import load_scene
    from gesturefsm.ui.live import LiveLoop

    scene = load_scene(shipped.path("scenes/all_tasks.yaml"))
    engine = Engine(load_behaviour(shipped.path("behaviours/thesis.yaml"), scene), scene)
    frames = list(SyntheticHand([{"pose": "open_hand", "hold": 30.0}], Variability(seed=1)))
    return LiveLoop(engine, FrameClock(frames)), "synthetic hand (held still)"
