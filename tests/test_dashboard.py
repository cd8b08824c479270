"""The dashboard as an operator uses it: keys change what the live loop does, panels show it."""

import asyncio

from gesturefsm.ui.dashboard import Dashboard, demo, hand_view, joint_bars


def _run(script):
    async def go():
        loop, source = demo()
        app = Dashboard(loop, source)
        try:
            async with app.run_test(size=(140, 40)) as pilot:
                await pilot.pause(1.0)
                return await script(app, pilot, loop)
        finally:
            loop.stop()
    return asyncio.run(go())


def test_the_demo_runs_at_sensor_rate_and_says_its_source():
    async def script(app, pilot, loop):
        s = loop.snapshot
        assert s is not None and s.loop_hz > 80         # the loop keeps ~100 Hz with the UI on top
        assert app.refreshes >= 10                       # the panels refresh (20 Hz target)
        assert app.sub_title == "source: synthetic hand (demo operator)"
        assert "interactive" in str(app.query_one("#state").render())
    _run(script)


def test_estop_key_stops_and_reset_resumes():
    async def script(app, pilot, loop):
        await pilot.press("e")
        await pilot.pause(0.3)
        assert loop.snapshot.tick.state == "estop"
        assert "E-STOP" in str(app.query_one("#safety").render())
        await pilot.press("m")                            # nothing else moves it while stopped
        await pilot.pause(0.2)
        assert loop.snapshot.tick.state == "estop"
        await pilot.press("r")
        await pilot.pause(0.3)
        assert loop.snapshot.tick.state == "interactive/free"
    _run(script)


def test_mode_key_switches_mode():
    async def script(app, pilot, loop):
        await pilot.press("m")
        await pilot.pause(0.3)
        assert loop.snapshot.tick.state == "iterative"
        assert "iterative" in str(app.query_one("#state").render())
    _run(script)


def test_panels_render_plain_text():
    assert "no hand" in hand_view({})
    import numpy as np
    bars = joint_bars(np.zeros(7), -np.ones(7), np.ones(7))
    assert bars.count("\n") == 6 and "j7" in bars
