"""The live loop in its own thread, at the sensor rate, for the dashboard to watch.

The loop owns the engine; the dashboard only reads the latest :class:`Snapshot`
(made from the engine's :class:`Tick`, swapped under a lock, never blocking the
loop) and posts commands that the loop hands to the engine's command methods
between ticks: e-stop and reset, keys standing in for gestures and key commands
(scrubbing the path is the behaviour's ``key.scrub_*`` transition), live settings
and saving them, recording. What a command did comes back as a line in
:attr:`LiveLoop.messages`.
"""

from __future__ import annotations

import queue
import re
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gesturefsm.machine.engine import Engine, Playback, Tick
from gesturefsm.ui.panels import event_line


LABEL = re.compile(r"^[A-Za-z][A-Za-z0-9_]*(#[A-Za-z0-9_]+)?$")  # a dataset label[#variant]


@dataclass(eq=False)  # the dashboard's reactive compares snapshots: by identity, not their arrays
class Snapshot:
    """What the dashboard draws from one tick: the tick, the hand's features, the joints (rad) and
    their limits, manipulability, timings (ms, Hz), recent events, probabilities, playback, recording."""

    tick: Tick
    hand: dict  # side -> ProcessedFrame values (the latest)
    q: np.ndarray
    limits: tuple[np.ndarray, np.ndarray]
    manipulability: float
    ik_ms: float
    loop_hz: float
    tick_ms: float
    events: list = field(default_factory=list)  # recent event strings, newest last
    probabilities: dict = field(default_factory=dict)  # side -> {class: p} (learned recognizers)
    playback: Playback | None = None
    recording: str | None = None  # "label 1.2 / 2.0 s" while recording
    tops: dict = field(default_factory=dict)  # side -> the gesture selected now (last frame seen)
    last_dynamic: tuple | None = None  # (gesture, probability, t) of the latest dynamic gesture
    criteria: list = field(default_factory=list)  # a scenario's criteria.Outcome, judged every 0.1 s
    result: str | None = None  # "PASS" / "FAIL" once a scenario's operator is done
    source_problem: str | None = None  # a camera that stopped, said by the source


@dataclass
class _Recording:
    path: Path
    label: str
    seconds: float
    writer: object  # a RecordingWriter: frames are on disk as they arrive
    frames: int = 0
    t0: float | None = None
    last_t: float = 0.0


def next_rep(folder: Path, user: str, label: str) -> int:
    """The next free repetition number of ``label`` for ``user`` in a dataset folder."""
    from gesturefsm.hand.dataset import parse_name

    d = Path(folder) / user
    names = [parse_name(f.stem) for f in d.glob("*")] if d.is_dir() else []
    return (
        max((int(rep) for lab, var, rep in names if rep and (f"{lab}#{var}" if var else lab) == label), default=0) + 1
    )


class LiveLoop:
    """The engine driven by a source (or an operator) in a worker thread; the dashboard reads
    :attr:`snapshot` and posts commands."""

    def __init__(
        self,
        engine: Engine,
        frames_until,
        operator=None,
        realtime: bool = True,
        seconds: float = 1e9,
        criteria=(),
        time_limit: float | None = None,
        observers=(),
    ):
        """``criteria`` (a scenario's) are judged live; the result comes once the ``operator``
        is done and the arm has settled for a second, or at ``time_limit``. ``observers``: the
        pipeline's (already seeing the engine's ticks), finished by :meth:`finish_observers`."""
        self.engine = engine
        self.observers = list(observers)
        self.criteria = list(criteria)
        self.time_limit = time_limit
        self.frames_until = frames_until
        self.operator = operator
        self.realtime = realtime or engine.wall_clock  # a real arm runs on the wall clock
        self.seconds = seconds
        self.commands: queue.Queue = queue.Queue()
        self._lock = threading.Lock()
        self._snap: Snapshot | None = None
        self._stop = threading.Event()
        self.events: deque = deque(maxlen=200)
        self.messages: deque = deque(maxlen=50)
        self.error: str | None = None
        self.done = False
        self._rec: _Recording | None = None
        self._last_dynamic: tuple | None = None
        self._listener = None
        self._listen_period = 0.0
        self._told = 0.0

    def finish_observers(self) -> list[str]:
        """Once the loop is over: the observers write what they kept (a recording of the
        session); the lines that tell the user what was written."""
        from gesturefsm.observers import finish_observers

        return finish_observers(self.observers)

    def listen(self, callback, hz: float) -> None:
        """Call ``callback()`` (from the loop's thread) after a tick at most ``hz`` times a second,
        after every :meth:`say`, and once when the loop ends: the dashboard posts its message then."""
        self._listener, self._listen_period = callback, 1.0 / hz

    def _tell(self, now: float | None = None) -> None:
        if self._listener is None:
            return
        if now is not None:  # a tick: rate-limited; a message or the end: at once
            if now - self._told < self._listen_period:
                return
            self._told = now
        self._listener()

    @property
    def snapshot(self) -> Snapshot | None:
        """The latest :class:`Snapshot` (None before the first tick)."""
        with self._lock:
            return self._snap

    def stop(self) -> None:
        """Ask the loop to stop."""
        self._stop.set()

    def say(self, text: str) -> None:
        """Add a message for the dashboard to show."""
        self.messages.append(text)
        self._tell()

    # -- frames, with recording -------------------------------------------------------
    def _frames(self, t: float):
        frames = self.frames_until(t)
        rec = self._rec
        if rec is not None and frames:
            if rec.t0 is None:
                rec.t0 = frames[0].timestamp
            try:
                rec.writer.extend(frames)
            except OSError as e:  # the disk is full or gone: say so, keep what is on disk
                self._rec = None
                self.say(f"recording stopped: {rec.path}: {e.strerror} (record --recover keeps what was written)")
                return frames
            rec.frames += len(frames)
            rec.last_t = frames[-1].timestamp
            if frames[-1].timestamp - rec.t0 >= rec.seconds:
                self._finish_recording()
        return frames

    def _start_recording(self, folder: Path, user: str, label: str, seconds: float) -> None:
        from gesturefsm.errors import DataError
        from gesturefsm.hand.recording import EXT, RecordingWriter

        rep = next_rep(folder, user, label)
        path = folder / user / f"{label}-{rep}{EXT}"
        try:
            writer = RecordingWriter(path, user=user, label=label, rep=rep, source="dashboard")
        except (OSError, DataError) as e:
            self.say(f"not recording: {path}: {getattr(e, 'strerror', None) or e}")
            return
        self._rec = _Recording(path, label, seconds, writer)
        self.say(f"recording {label} for {seconds:.1f} s")

    def _finish_recording(self) -> None:
        from gesturefsm.errors import DataError

        rec, self._rec = self._rec, None
        try:
            path = rec.writer.close()
        except (OSError, DataError) as e:
            self.say(f"recording not saved: {rec.path}: {getattr(e, 'strerror', None) or e}")
            return
        self.say(f"recorded {rec.frames} frames -> {path}")

    # -- commands -----------------------------------------------------------------------
    def _apply(self, cmd: tuple, t: float) -> None:
        from gesturefsm.machine.settings import save_settings

        eng = self.engine
        kind = cmd[0]
        if kind == "estop":
            eng.estop()
        elif kind == "reset":
            eng.reset_estop()
        elif kind == "press":  # a key standing in for a gesture, or a key command
            if not eng.press(cmd[1]):
                self.say(
                    f"{cmd[1]}: held by the e-stop" if eng.ctx.estopped else f"{cmd[1]}: not taken in state {eng.state}"
                )
        elif kind == "set":
            try:
                eng.apply_setting(cmd[1], cmd[2])
                self.say(f"{cmd[1].split(':', 1)[1]} = {cmd[2]}")
            except (ValueError, KeyError) as e:
                self.say(f"not applied: {e}")
        elif kind == "save":
            try:
                paths = save_settings(eng, cmd[1])
                self.say("saved " + ", ".join(str(p) for p in paths))
            except OSError as e:
                self.say(f"not saved: {cmd[1]}: {e.strerror}")
        elif kind == "record":
            folder, user, label, seconds = cmd[1:]
            if not LABEL.match(label or ""):
                self.say(f"not recording: {label!r} is not a label (letters, digits, _ and #variant)")
                return
            self._start_recording(Path(folder), user, label, float(seconds))
        self.events.append(f"{t:7.2f} key   {' '.join(str(c) for c in cmd)}")

    def run(self) -> None:
        """The loop (in the dashboard's worker thread): scenarios' ``drive`` with a per-tick hook."""
        from gesturefsm.machine.drive import drive

        eng = self.engine
        limits = eng.joint_limits
        recent: deque = deque(maxlen=50)
        watch = None
        if self.criteria:
            from gesturefsm.scenario.criteria import Watch

            watch = Watch(eng)
            eng.observers.append(watch)
        judged: list = []
        result: list = [None]  # PASS / FAIL once the run is over
        judge_at = [0.0]  # criteria are judged every 0.1 s of the loop's time, and when the run is over
        finish = None
        if watch is not None:
            from gesturefsm.scenario.criteria import Finish

            finish = Finish(eng.arm.period, self.time_limit)

        def after_tick(tick: Tick) -> bool:
            for e in tick.events:
                self.events.append(event_line(e))
                if e.source == "dynamic" and e.kind == "onset":
                    self._last_dynamic = (e.gesture, e.probability, e.t)
            for kind, text in tick.notes:
                self.events.append(f"{tick.t:7.2f} {kind:5s} {text}")
            recent.append(time.perf_counter())
            hz = (len(recent) - 1) / (recent[-1] - recent[0]) if len(recent) > 1 else 0.0
            rec = self._rec
            recording = None
            if rec is not None:
                got = (rec.last_t - rec.t0) if rec.t0 is not None else 0.0
                recording = f"{rec.label} {got:.1f} / {rec.seconds:.1f} s"
            if finish is not None and result[0] is None:
                over = finish.over(tick.t, self.operator is not None and self.operator.done)
                if over or tick.t + 1e-9 >= judge_at[0]:
                    judge_at[0] = tick.t + 0.1
                    judged[:] = [c.evaluate(eng, watch, tick.t) for c in self.criteria]
                if over:
                    result[0] = "PASS" if all(o.ok for o in judged) else "FAIL"
                    self.events.append(f"{tick.t:7.2f} run   {result[0]}")
            snap = Snapshot(
                tick=tick,
                hand=tick.hand,
                q=tick.q,
                limits=limits,
                manipulability=tick.manipulability,
                ik_ms=tick.ik_ms,
                loop_hz=hz,
                tick_ms=sum(tick.stage_ms.values()),
                events=list(self.events)[-12:],
                probabilities=dict(tick.probabilities),
                playback=tick.playback,
                recording=recording,
                tops=tick.selected,
                last_dynamic=self._last_dynamic,
                criteria=list(judged),
                result=result[0],
                source_problem=getattr(self.frames_until, "problem", None),
            )
            with self._lock:
                self._snap = snap
            while not self.commands.empty():  # keys act between ticks
                self._apply(self.commands.get_nowait(), tick.t)
            self._tell(time.perf_counter())
            return self._stop.is_set()

        try:
            drive(eng, self._frames, self.seconds, self.operator, after_tick, self.realtime)
        except Exception as e:  # shown in the app, not as a traceback
            self.error = f"{type(e).__name__}: {e}"
        if self._rec is not None:  # stopped mid-recording: keep what was recorded, as a shorter sample
            self._finish_recording()
        self.done = True
        self._tell()
