"""Snapshots of the dashboard's pages at a fixed terminal size (pytest-textual-snapshot).

The demo runs 2 s of simulated time as fast as it can and stops, so every run
shows the same instant (the robot view: the last state it copied, at 1.76 s); ``stable`` hides the wall-clock figures (rates,
latencies). After a deliberate change of the layout: ``pytest tests/test_dashboard_snapshots.py
--snapshot-update`` and look at the new SVGs in tests/__snapshots__/.
"""

import pytest

from gesturefsm.ui.dashboard import Dashboard, demo


def _app():
    loop, source = demo(seconds=2.0, realtime=False)
    app = Dashboard(loop, source, stable=True)

    async def until_done(pilot):
        # the loop's last tick, and the robot view drawn from the last state it copied
        while not (loop.done and app.view is not None and app.view.caught_up()):
            await pilot.pause(0.1)
        await pilot.pause(0.3)  # a refresh after both

    return app, until_done


@pytest.mark.parametrize("size", [(150, 45), (120, 40)], ids=["150x45", "120x40"])
@pytest.mark.parametrize(
    "page, keys",
    [("main", ()), ("configure", ("2",)), ("record", ("3",)), ("evaluate", ("4",)), ("help", ("question_mark",))],
)
def test_page(snap_compare, page, keys, size):
    app, until_done = _app()

    async def before(pilot):
        await until_done(pilot)
        for k in keys:
            await pilot.press(k)
        await pilot.pause(0.3)

    assert snap_compare(app, terminal_size=size, run_before=before)
