"""Running a scenario headless: the operator, the live loop, the criteria.

Runs as fast as the simulation allows (``realtime`` paces it); stops when the
operator's script is done and the arm has settled, when a failure criterion
holds, or at the time limit. What a run writes besides its result (a log of every tick, a
video, a Rerun recording) its observers write: :mod:`gesturefsm.observers`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from gesturefsm.machine.drive import drive
from gesturefsm.machine.engine import Engine, Tick
from gesturefsm.observers import ObserverSpec
from gesturefsm.pipeline import PipelineSpec, build, build_engine
from gesturefsm.robot.robotspec import RobotSpec
from gesturefsm.scenario.criteria import Finish, Outcome, Watch
from gesturefsm.scenario.spec import Scenario


@dataclass
class RunResult:
    """One scenario run: success, simulated and wall time (s), the criteria's outcomes, the task time
    (s, None when not done), gestures detected, safety events, collisions, why it stopped, what failed,
    and what its observers wrote (a line each, to tell the user)."""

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
    wrote: list[str] = field(default_factory=list)  # what the observers wrote, a line each
    arm: dict = field(default_factory=dict)  # which arm ran it: name, joints, tool, and the scene's scale for it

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
            "arm": self.arm,
        }


def make_engine(sc: Scenario, gui: bool = False, robot: RobotSpec | None = None) -> Engine:
    """The scenario's engine (:func:`gesturefsm.pipeline.build_engine`): its recognizer (the rules,
    or its trained models) and its robot: ``robot``, else the scenario's, else the scene's."""
    return build_engine(PipelineSpec(scenario=sc, robot=robot, gui=gui))


def arm_summary(model, scene_scale: float) -> dict:
    """Which arm ran a scenario, for its result: name, joint count, tool, and the scale its scene
    was fitted by (1 for the iiwa)."""
    return {
        "name": model.name,
        "joints": len(model.joint_names),
        "tool": model.tool,
        "scene_scale": round(float(scene_scale), 4),
    }


def run(
    sc: Scenario,
    seed: int | None = None,
    skill: str | None = None,
    realtime: bool = False,
    gui: bool = False,
    progress=None,
    robot: RobotSpec | None = None,
    observers: list[ObserverSpec] = (),
    observe=None,
) -> RunResult:
    """Run one scenario; ``seed``/``skill`` override the operator's (for studies); ``robot``
    the backend. A robot on the wall clock (a real arm) paces the run at real time.
    ``observers`` write what they see (a log, a video, a Rerun recording: see
    :mod:`gesturefsm.observers`); the result's ``wrote`` says what they wrote. ``observe(engine)``
    returns one more observer of code's own or a list of them (a study counting the actions of a
    run), whose ``finish()``, if it has one, is called before the engine closes. Any observer's
    ``judged(t, outcomes, final)``, if it has one, hears the criteria as they are judged."""
    pipe = build(PipelineSpec(scenario=sc, robot=robot, gui=gui, seed=seed, skill=skill, observers=list(observers)))
    engine, operator, frames_until, finished = pipe.engine, pipe.operator, pipe.frames_until, pipe.finished
    realtime = realtime or engine.wall_clock or pipe.live
    watch = Watch(engine)
    engine.observers.append(watch)
    try:
        extras = observe(engine) if observe is not None else []
    except BaseException:
        pipe.close()
        raise
    extras = [e for e in (extras if isinstance(extras, list) else [extras]) if e is not None]
    engine.observers.extend(extras)
    judges = [e.judged for e in pipe.observers + extras if hasattr(e, "judged")]
    dt = engine.arm.period
    wall0 = time.perf_counter()
    state = {"stopped": "time limit", "failed_by": []}
    finish = Finish(dt)  # the time limit is drive's: its last tick is the run's last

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
        if finish.over(tick.t, finished()):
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
        result = RunResult(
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
            arm=arm_summary(engine.arm.model, getattr(engine.scene, "scale", 1.0)),
        )
    finally:
        for extra in extras:
            if hasattr(extra, "finish"):
                extra.finish()
        pipe.close()
    result.wrote = pipe.said
    return result
