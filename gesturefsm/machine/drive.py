"""The one loop that steps an engine through simulated (or real) time.

Scenarios, studies, tests and the dashboard all move an :class:`Engine` with
:func:`drive`; only what feeds it frames and what watches its ticks differ.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from gesturefsm.machine.engine import Engine, Tick


def drive(
    engine: Engine,
    frames_until,
    seconds: float,
    operator=None,
    stop: Callable[[Tick], bool] | None = None,
    realtime: bool = False,
) -> Tick | None:
    """Step ``engine`` for ``seconds`` of simulated time, feeding it ``frames_until(t)``.

    ``operator`` (a simulated person, or None) sees the tool after each tick, as a person
    watching the arm would; ``stop(tick)`` returning True ends early; ``realtime`` paces
    the ticks at the wall clock. Returns the last tick."""
    dt = engine.arm.period
    t = engine.t
    end = t + seconds
    tick = None
    wall0, t_start = time.perf_counter(), t
    while t < end - 1e-9:
        t += dt
        tick = engine.step(t, frames_until(t))
        if operator is not None:
            operator.observe(tick.tool, tick.status, engine.ctx.mapping, tick.held)
        if stop is not None and stop(tick):
            break
        if realtime:
            lag = (t - t_start) - (time.perf_counter() - wall0)
            if lag > 0:
                time.sleep(lag)
    return tick
