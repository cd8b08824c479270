"""Running a scenario headless: the operator, the live loop, the criteria.

Runs as fast as the simulation allows (``realtime`` paces it); stops when the
operator's script is done and the arm has settled, when a failure criterion
holds, or at the time limit. The log (JSON lines) holds every tick's frames'
recognitions, machine state and robot pose, and what the operator noted (a step done, a step
given up after its patience), so a run can be replayed and read.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gesturefsm.machine.drive import drive
from gesturefsm.machine.engine import Engine, Tick
from gesturefsm.pipeline import PipelineSpec, build, build_engine
from gesturefsm.robot.robotspec import RobotSpec
from gesturefsm.scenario.operator import Operator
from gesturefsm.scenario.criteria import Outcome, Watch
from gesturefsm.scenario.spec import Scenario


@dataclass
class RunResult:
    """One scenario run: success, simulated and wall time (s), the criteria's outcomes, the task time
    (s, None when not done), gestures detected, safety events, collisions, why it stopped, what failed."""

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
        """The result as a JSON-ready dict (times rounded to ms)."""
        return {
            "success": self.success,
            "sim_s": round(self.sim_s, 3),
            "wall_s": round(self.wall_s, 3),
            "criteria": [o.as_dict() for o in self.criteria],
            "task_s": self.task_s,
            "gestures": self.gestures,
            "safety_events": self.safety_events,
            "collisions": self.collisions,
            "stopped": self.stopped,
            "failed_by": [o.as_dict() for o in self.failed_by],
        }


def make_engine(sc: Scenario, gui: bool = False, robot: RobotSpec | None = None) -> Engine:
    """The scenario's engine (:func:`gesturefsm.pipeline.build_engine`): its recognizer (the rules,
    or its trained models) and its robot: ``robot``, else the scenario's, else the scene's."""
    return build_engine(PipelineSpec(scenario=sc, robot=robot, gui=gui))


def run(
    sc: Scenario,
    seed: int | None = None,
    skill: str | None = None,
    realtime: bool = False,
    gui: bool = False,
    log_path: str | None = None,
    progress=None,
    robot: RobotSpec | None = None,
    observe=None,
    observers=(),
) -> RunResult:
    """Run one scenario; ``seed``/``skill`` override the operator's (for studies); ``robot``
    the backend. A robot on the wall clock (a real arm) paces the run at real time.
    ``observers`` see every tick too (a study counting the actions of a run); ``observe(engine)``
    returns one more or a list of them (e.g. a video recorder, a Rerun recording), whose
    ``finish()``, if it has one, is called before the engine closes, and whose ``judged(t,
    outcomes, final)``, if it has one, hears the criteria as they are judged."""
    pipe = build(PipelineSpec(scenario=sc, robot=robot, gui=gui, seed=seed, skill=skill))
    engine, operator, frames_until, finished = pipe.engine, pipe.operator, pipe.frames_until, pipe.finished
    realtime = realtime or engine.wall_clock or pipe.live
    watch = Watch(engine)
    engine.observers.append(watch)
    engine.observers.extend(observers)
    extras = observe(engine) if observe is not None else []
    extras = [e for e in (extras if isinstance(extras, list) else [extras]) if e is not None]
    engine.observers.extend(extras)
    judges = [e.judged for e in extras if hasattr(e, "judged")]
    logf = None
    if log_path:
        Path(log_path).parent.mkdir(parents=True, exist_ok=True)
        logf = open(log_path, "w")
        engine.observers.append(_log_writer(logf, operator))
    dt = engine.arm.period
    wall0 = time.perf_counter()
    state = {"stopped": "time limit", "done_for": 0.0, "failed_by": []}

    def stop(tick: Tick) -> bool:
        k = round(tick.t / dt)
        if progress is not None and k % 100 == 0:
            progress(tick.t)
        if sc.failures and k % 10 == 0:
            judged = [c.evaluate(engine, watch, tick.t) for c in sc.failures]
            for judge in judges:
                judge(tick.t, judged)
            state["failed_by"] = [o for o in judged if o.ok]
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
        outcomes = [c.evaluate(engine, watch, t) for c in sc.criteria]
        ok = all(o.ok for o in outcomes) and not failed_by
        for judge in judges:
            judge(t, outcomes, final=True)
        return RunResult(
            ok,
            t,
            time.perf_counter() - wall0,
            outcomes,
            round(t, 2) if ok else None,
            watch.gestures,
            engine.safety_events,
            watch.collisions,
            stopped,
            failed_by,
        )
    finally:
        if logf:
            logf.close()
        for extra in extras:
            if hasattr(extra, "finish"):
                extra.finish()
        pipe.close()


def _log_writer(logf, operator: Operator | None):
    """An observer writing each tick as a JSON line; a tick at which the operator noted something
    (a step done, a step given up after its patience) carries it as ``operator``."""
    noted = 0

    def write(tick: Tick) -> None:
        nonlocal noted
        row = _log_row(tick)
        if operator is not None and len(operator.log) > noted:
            row["operator"] = [text for _, text in operator.log[noted:]]
            noted = len(operator.log)
        logf.write(json.dumps(row) + "\n")

    return write


def _log_row(tick: Tick) -> dict:
    return {
        "t": round(tick.t, 4),
        "state": tick.state,
        "tops": tick.tops,
        "status": tick.status,
        "events": [[e.kind, e.gesture, e.side, round(e.held_s, 2)] for e in tick.events],
        "triggers": tick.triggers,
        "target": np.round(tick.target, 5).tolist(),
        "tool": np.round(tick.tool, 5).tolist(),
        "q": np.round(tick.q, 5).tolist(),
        "safety": tick.safety,
        "notes": tick.notes,
    }
