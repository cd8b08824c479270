"""Running a scenario headless: the operator, the live loop, the criteria.

Runs as fast as the simulation allows (``realtime`` paces it); stops when the
operator's script is done and the arm has settled, when a failure criterion
holds, or at the time limit. The log (JSON lines) holds every tick's frames'
recognitions, machine state and robot pose, so a run can be replayed and read.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field

import numpy as np

from gesturefsm.hand.recording import FrameClock, load_any
from gesturefsm.machine.engine import Engine, Tick
from gesturefsm.robot.interface import RobotSpec, cannot_check, open_robot
from gesturefsm.scenario.operator import Operator, bank_for
from gesturefsm.scenario.spec import Criterion, Scenario


@dataclass
class Outcome:
    criterion: str
    ok: bool
    why: str
    checked: bool = True   # False: this robot backend cannot observe what it needs (ok is False then)

    def as_dict(self) -> dict:
        d = {"criterion": self.criterion, "ok": self.ok, "why": self.why}
        return d if self.checked else {**d, "checked": False}


@dataclass
class RunResult:
    success: bool
    sim_s: float
    wall_s: float
    criteria: list[Outcome]
    task_s: float | None
    gestures: dict[str, int]
    safety_events: list
    collisions: list
    stopped: str
    failed_by: list[Outcome] = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"success": self.success, "sim_s": round(self.sim_s, 3), "wall_s": round(self.wall_s, 3),
                "criteria": [o.as_dict() for o in self.criteria], "task_s": self.task_s,
                "gestures": self.gestures, "safety_events": self.safety_events,
                "collisions": self.collisions, "stopped": self.stopped,
                "failed_by": [o.as_dict() for o in self.failed_by]}


class _Watch:
    """Tracks what criteria need over the run (socket history, collisions, clicks)."""

    def __init__(self, engine: Engine):
        self.engine = engine
        self.max_opening: dict[tuple, float] = {}
        self.closed_after_open: dict[tuple, bool] = {}
        self.collisions: list[tuple[float, str]] = []
        self.contacts_seen = False    # the robot reported contacts at least once (a real arm may never)
        self.gestures: dict[str, int] = {}
        self.done_at: dict[str, float] = {}

    def __call__(self, tick: Tick) -> None:
        sim = self.engine.sim
        for d in sim.scene.drawers:
            for k in range(d.sockets):
                o = sim.socket_opening(d.name, k)
                key = (d.name, k)
                self.max_opening[key] = max(self.max_opening.get(key, 0.0), o)
                if self.max_opening[key] > 0.05 and o < 0.02:
                    self.closed_after_open[key] = True
        contacts = sim.contacts()
        self.contacts_seen = self.contacts_seen or contacts is not None
        for a, b in contacts or ():
            if not self.collisions or self.collisions[-1][1] != f"{a}-{b}":
                self.collisions.append((round(tick.t, 2), f"{a}-{b}"))
        for e in tick.events:
            if e.kind == "onset" and e.gesture not in ("none", "unknown", "no_hand"):
                self.gestures[e.gesture] = self.gestures.get(e.gesture, 0) + 1


def _unobserved(c: Criterion, engine: Engine, watch: _Watch) -> str | None:
    """What ``c`` needs that the robot does not observe, or None."""
    sim, a = engine.sim, c.args
    name = a.get("box") or a.get("drawer") or a.get("button")
    if name is not None and not sim.observes(name):
        return f"{name}'s state"
    if c.kind == "no_collision" and not watch.contacts_seen:
        return "contact"
    return None


def evaluate(c: Criterion, engine: Engine, watch: _Watch, t: float) -> Outcome:
    sim = engine.sim
    a = c.args
    missing = _unobserved(c, engine, watch)
    if missing is not None:
        return Outcome(c.text, False, cannot_check(sim, missing), checked=False)
    if c.kind == "box_in_goal":
        box = next(b for b in sim.scene.boxes if b.name == a["box"])
        p = sim.box_position(box.name)
        ok = box.goal.contains(p) and sim.hold is None
        why = (f"box at {np.round(p, 3).tolist()}, goal {np.round(box.goal.center, 3).tolist()} "
               f"± {np.round(box.goal.size / 2, 3).tolist()}" + ("; still held" if sim.hold else ""))
        return Outcome(c.text, ok, why)
    if c.kind == "socket_opened":
        m = watch.max_opening.get((a["drawer"], a["socket"]), 0.0)
        return Outcome(c.text, m >= a["min"] - 1e-3, f"opened to {m:.3f} m at most (needed {a['min']} m)")
    if c.kind == "socket_closed":
        key = (a["drawer"], a["socket"])
        now = sim.socket_opening(*key)
        ok = watch.closed_after_open.get(key, False) and now <= a["max"]
        return Outcome(c.text, ok, f"now open {now:.3f} m; {'was' if watch.closed_after_open.get(key) else 'never'} "
                                   "closed again after opening")
    if c.kind == "clicks":
        n = sim.clicks(a["button"])
        return Outcome(c.text, n == a["count"], f"clicked {n} time(s), wanted {a['count']}")
    if c.kind == "no_collision":
        return Outcome(c.text, not watch.collisions,
                       "no contact" if not watch.collisions else f"contacts: {watch.collisions[:5]}")
    if c.kind == "no_safety_stop":
        stops = [e for e in engine.safety_events if e[1] == "estop"]
        return Outcome(c.text, not stops, "none" if not stops else f"e-stops at {[s[0] for s in stops]}")
    if c.kind == "state":
        st = engine.state
        return Outcome(c.text, st == a["state"] or st.startswith(a["state"] + "/"), f"the machine is in {st}")
    if c.kind == "within":
        return Outcome(c.text, t <= a["seconds"], f"took {t:.1f} s (limit {a['seconds']} s)")
    raise AssertionError(c.kind)


def drive(engine: Engine, frames_until, seconds: float, operator: Operator | None = None,
          stop=None, realtime: bool = False) -> Tick | None:
    """Step ``engine`` for ``seconds`` of simulated time, feeding it ``frames_until(t)``;
    ``stop(tick)`` returning True ends early; ``realtime`` paces the ticks at the wall
    clock. Returns the last tick. The one loop scenarios, tests and the dashboard share."""
    dt = engine.sim.period
    t = engine.t
    end = t + seconds
    tick = None
    wall0, t_start = time.perf_counter(), t
    while t < end - 1e-9:
        t += dt
        tick = engine.step(t, frames_until(t))
        if operator is not None:
            operator.observe(tick.tool, tick.status, engine.ctx.mapping)
        if stop is not None and stop(tick):
            break
        if realtime:
            lag = (t - t_start) - (time.perf_counter() - wall0)
            if lag > 0:
                time.sleep(lag)
    return tick


def make_engine(sc: Scenario, gui: bool = False, robot: RobotSpec | None = None) -> Engine:
    """The scenario's engine, with its recognizer (the rules, or its trained models) and its
    robot: ``robot``, else the scenario's, else the scene's, else the simulation."""
    from gesturefsm.recognize.factory import make_recognizer

    recognizer = make_recognizer(sc.behaviour.gestures, sc.model, sc.dynamic_model)
    return Engine(sc.behaviour, sc.scene, open_robot(robot or sc.robot, sc.scene, gui), recognizer=recognizer)


def make_operator(sc: Scenario, seed: int | None = None, skill: str | None = None):
    """(operator or None, frames_until, finished): the simulated operator, or the recording replayed."""
    op_cfg = dict(sc.operator)
    if seed is not None:
        op_cfg["seed"] = seed
    if skill is not None:
        op_cfg["skill"] = skill
    if "script" in op_cfg:
        operator = Operator(op_cfg["script"], sc.scene, op_cfg["skill"], op_cfg["seed"], where=sc.path,
                            bank=bank_for(op_cfg))
        return operator, operator.frames_until, lambda: operator.done
    if "source" in op_cfg:
        return (None, *camera_frames(op_cfg["source"]))
    clock = FrameClock(load_any(op_cfg["recording"])[0])
    return None, clock, lambda: clock.done


def camera_frames(cfg: dict):
    """(frames_until, finished) of a scenario's camera source: a video decoded as the simulated
    clock advances, or a webcam read live in a thread."""
    from gesturefsm.hand.video import VideoSource, WebcamSource

    opts = {"camera": cfg["camera"], "model": cfg["model"], "width": cfg["width"]}
    if cfg["kind"] == "video":
        from gesturefsm.hand.streamclock import StreamClock

        clock = StreamClock(VideoSource(cfg["file"], **opts))
        return clock, lambda: clock.done
    from gesturefsm.hand.threaded import LiveFrames

    live = LiveFrames(WebcamSource(cfg["index"], reconnect=True, **opts))
    return live, lambda: False


def run(sc: Scenario, seed: int | None = None, skill: str | None = None, realtime: bool = False,
        gui: bool = False, log_path: str | None = None, progress=None, robot: RobotSpec | None = None,
        observe=None, observers=()) -> RunResult:
    """Run one scenario; ``seed``/``skill`` override the operator's (for studies); ``robot``
    the backend. A robot on the wall clock (a real arm) paces the run at real time.
    ``observers`` see every tick too (a study counting the actions of a run); ``observe(engine)``
    returns one more (e.g. a video recorder), whose ``finish()``, if it has one, is called
    before the engine closes."""
    engine = make_engine(sc, gui, robot)
    realtime = realtime or engine.sim.realtime
    watch = _Watch(engine)
    engine.observers.append(watch)
    engine.observers.extend(observers)
    extra = observe(engine) if observe is not None else None
    if extra is not None:
        engine.observers.append(extra)
    logf = open(log_path, "w") if log_path else None
    if logf:
        engine.observers.append(lambda tick: logf.write(json.dumps(_log_row(tick)) + "\n"))
    operator, frames_until, finished = make_operator(sc, seed, skill)
    if "source" in sc.operator:   # camera landmarks jitter: filter as every camera source does
        from gesturefsm.hand.pipeline import HandPipeline
        from gesturefsm.hand.video import CAMERA_FILTER

        engine.hand = HandPipeline(filter_factory=CAMERA_FILTER.factory())
        realtime = realtime or sc.operator["source"]["kind"] == "webcam"
    dt = engine.sim.period
    wall0 = time.perf_counter()
    state = {"stopped": "time limit", "done_for": 0.0, "failed_by": []}

    def stop(tick: Tick) -> bool:
        k = round(tick.t / dt)
        if progress is not None and k % 100 == 0:
            progress(tick.t)
        if sc.failures and k % 10 == 0:
            state["failed_by"] = [o for o in (evaluate(c, engine, watch, tick.t) for c in sc.failures) if o.ok]
            if state["failed_by"]:
                state["stopped"] = "failure criterion"
                return True
        state["done_for"] = state["done_for"] + dt if finished() else 0.0
        if state["done_for"] >= 1.0:
            state["stopped"] = "script done"
            return True
        return False

    try:
        tick = drive(engine, frames_until, sc.time_limit, operator, stop, realtime)
        t = tick.t if tick is not None else 0.0
        stopped, failed_by = state["stopped"], state["failed_by"]
        outcomes = [evaluate(c, engine, watch, t) for c in sc.criteria]
        ok = all(o.ok for o in outcomes) and not failed_by
        return RunResult(ok, t, time.perf_counter() - wall0, outcomes, round(t, 2) if ok else None,
                         watch.gestures, engine.safety_events, watch.collisions, stopped, failed_by)
    finally:
        if logf:
            logf.close()
        if extra is not None and hasattr(extra, "finish"):
            extra.finish()
        engine.close()


def _log_row(tick: Tick) -> dict:
    return {"t": round(tick.t, 4), "state": tick.state, "tops": tick.tops, "status": tick.status,
            "events": [[e.kind, e.gesture, e.side, round(e.held_s, 2)] for e in tick.events],
            "triggers": tick.triggers, "target": np.round(tick.target, 5).tolist(),
            "tool": np.round(tick.tool, 5).tolist(), "q": np.round(tick.q, 5).tolist(),
            "safety": tick.safety, "notes": tick.notes}
