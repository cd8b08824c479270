"""The live loop in its own thread, at the sensor rate, for the dashboard to watch.

The loop owns the engine; the dashboard only reads the latest :class:`Snapshot`
(swapped under a lock, never blocking the loop) and posts commands (e-stop,
reset, triggers) that the loop applies between ticks.
"""

from __future__ import annotations

import queue
import threading
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from gesturefsm.machine.engine import Engine, Tick


@dataclass
class Snapshot:
    tick: Tick
    hand: dict                       # side -> ProcessedFrame values (the latest)
    q: np.ndarray
    limits: tuple[np.ndarray, np.ndarray]
    manipulability: float
    ik_ms: float
    loop_hz: float
    tick_ms: float
    events: list = field(default_factory=list)   # recent event strings, newest last


class LiveLoop:
    def __init__(self, engine: Engine, frames_until, operator=None, realtime: bool = True, seconds: float = 1e9):
        self.engine = engine
        self.frames_until = frames_until
        self.operator = operator
        self.realtime = realtime
        self.seconds = seconds
        self.commands: queue.Queue = queue.Queue()
        self._lock = threading.Lock()
        self._snap: Snapshot | None = None
        self._stop = threading.Event()
        self.events: deque = deque(maxlen=200)
        self.error: str | None = None

    @property
    def snapshot(self) -> Snapshot | None:
        with self._lock:
            return self._snap

    def stop(self) -> None:
        self._stop.set()

    def run(self) -> None:
        """The loop (in the dashboard's worker thread): scenarios' ``drive`` with a per-tick hook."""
        from gesturefsm.scenario.runner import drive

        eng = self.engine
        recent: deque = deque(maxlen=50)

        def after_tick(tick: Tick) -> bool:
            for e in tick.events:
                self.events.append(str(e))
            for kind, text in tick.notes:
                self.events.append(f"{tick.t:7.2f} {kind:5s} {text}")
            recent.append(time.perf_counter())
            hz = (len(recent) - 1) / (recent[-1] - recent[0]) if len(recent) > 1 else 0.0
            ik = eng.controller.status.ik
            snap = Snapshot(tick, {s: pf.values for s, pf in eng.ctx.hand.items()}, tick.q,
                            (eng.controller.limits.lower, eng.controller.limits.upper),
                            ik.manipulability if ik else float("nan"), ik.ms if ik else 0.0, hz,
                            sum(tick.stage_ms.values()), list(self.events)[-12:])
            with self._lock:
                self._snap = snap
            while not self.commands.empty():  # keys act between ticks
                cmd = self.commands.get_nowait()
                if cmd == "estop":
                    eng.estop()
                elif cmd == "reset":
                    eng.reset_estop()
                else:
                    eng.fire(cmd)
                self.events.append(f"{tick.t:7.2f} key   {cmd}")
            return self._stop.is_set()

        try:
            drive(eng, self.frames_until, self.seconds, self.operator, after_tick, self.realtime)
        except Exception as e:  # shown in the app, not as a traceback
            self.error = f"{type(e).__name__}: {e}"
