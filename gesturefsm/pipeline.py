"""One pipeline from one spec: a hand source (or a simulated operator), its filter, the
recognizers, the behaviour, the robot, ready to run.

A :class:`PipelineSpec` is what a scenario's YAML, the CLI's flags and code each produce;
:func:`build` is the one function that turns it into running pieces (a :class:`Pipeline`).
The CLI, the dashboard, the scenario runner and the benches all call it. Sources come from
:data:`gesturefsm.hand.source.SOURCES`, robots from :func:`gesturefsm.robot.robot.open_robot`,
observers (a Rerun recording, a video, a log) from :data:`gesturefsm.observers.OBSERVERS`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from gesturefsm import shipped
from gesturefsm.hand.source import SourceSpec, filter_spec, is_camera, open_source
from gesturefsm.machine.engine import Engine
from gesturefsm.observers import ObservedRun, ObserverSpec, check_observer, finish_observers, open_observer
from gesturefsm.robot.robot import open_robot
from gesturefsm.robot.robotspec import RobotSpec

DEFAULT_SCENE = "scenes/all_tasks.yaml"
DEFAULT_BEHAVIOUR = "behaviours/thesis.yaml"

# the shipped demo's operator: a box to its goal, then a button, then home
DEMO_SCRIPT = [
    {"reach": "box_a"},
    {"pose": "grab", "seconds": 0.4},
    {"reach": "goal:box_a"},
    {"pose": "open_hand", "seconds": 0.6},
    {"reach": "button_1"},
    {"gesture": "pin"},
    {"pose": "open_hand", "seconds": 1.0},
    {"reach": "home"},
]


@dataclass
class PipelineSpec:
    """Everything a run is made of. ``source``: the hand source (None: the scenario's operator,
    or without a scenario the demo's simulated operator). ``scenario``: a scenario file or a
    loaded :class:`~gesturefsm.scenario.spec.Scenario` (its scene, behaviour, models, operator);
    without one ``scene`` and ``behaviour`` (default: the shipped demo's). ``robot``: the backend
    (None: the scenario's, else the scene's). ``paced``: the loop runs on the wall clock (the
    dashboard), so a video plays at its own rate in a thread rather than decoding as a simulated
    clock advances. ``seed``/``skill`` override the operator's. ``observers`` see every tick
    and write what they kept when the pipeline closes; ``title`` names the run to them (default:
    the scenario's file, else what the input is)."""

    source: SourceSpec | None = None
    scenario: object | None = None
    scene: str | None = None
    behaviour: str | None = None
    robot: RobotSpec | None = None
    gui: bool = False
    paced: bool = False
    seed: int | None = None
    skill: str | None = None
    observers: list[ObserverSpec] = field(default_factory=list)
    title: str | None = None
    models: list[str] = field(default_factory=list)  # trained model folders, each in place of the part it gives
    arm: str | None = None  # a shipped arm's name or an arm file, in place of the scenario's or the robot's


@dataclass
class Pipeline:
    """The running pieces: the engine (behaviour, recognizers, robot), ``frames_until(t)`` giving
    the frames up to ``t`` seconds, ``finished()`` once the input is spent, the simulated operator
    (or None), what the input is, and the scenario (or None)."""

    engine: Engine
    frames_until: Callable[[float], list]
    finished: Callable[[], bool]
    operator: object | None = None
    what: str = ""
    scenario: object | None = None
    live: bool = False  # frames arrive on the wall clock (a device, a video at its own rate)
    sources: list = field(default_factory=list)  # what to close beside the engine
    source: SourceSpec | None = None  # the hand source asked for (None: a simulated operator, a replay)
    observers: list = field(default_factory=list)  # opened from the spec's, in its order
    said: list[str] = field(default_factory=list)  # what the observers wrote, once closed

    def observed(self, title: str | None = None) -> ObservedRun:
        """What the observers are told of this run (``title``: what it is called, default the
        scenario's file, else what the input is)."""
        sc_path = getattr(self.scenario, "path", None)
        return ObservedRun(
            title or (str(sc_path) if sc_path is not None else self.what),
            self.engine,
            self.engine.behaviour.gestures.names,
            self.source is not None and is_camera(self.source.name),
            self.operator,
        )

    def close(self) -> None:
        """Finish the observers (the robot still stands: a last picture of it), then close the
        sources and the robot; what the observers wrote is then in :attr:`said`."""
        try:
            self.said = finish_observers(self.observers)
        finally:
            for src in self.sources:
                src.close()
            self.engine.close()


def build_engine(spec: PipelineSpec) -> Engine:
    """The engine of ``spec``: a scenario's (its recognizer, the rules or its trained models, and
    its robot), else ``spec.scene``'s robot driven by ``spec.behaviour``; ``spec.robot`` replaces
    the robot either way, and each of ``spec.models`` the part of the recognizer it gives (after
    the scenario's own)."""
    from gesturefsm.machine.behaviour import load_behaviour
    from gesturefsm.recognize.factory import make_recognizer
    from gesturefsm.robot.scene import load_scene

    sc = _scenario(spec)
    if sc is not None:
        recognizer = make_recognizer(sc.behaviour.gestures, sc.model, sc.dynamic_model, spec.models)
        robot = open_robot(spec.robot or sc.robot, sc.scene, spec.gui)
        return Engine(sc.behaviour, sc.scene, robot, recognizer=recognizer)
    scene = load_scene(spec.scene or shipped.path(DEFAULT_SCENE), _arm(spec))
    behaviour = load_behaviour(spec.behaviour or shipped.path(DEFAULT_BEHAVIOUR), scene)
    recognizer = make_recognizer(behaviour.gestures, models=spec.models)  # models checked before the robot opens
    return Engine(behaviour, scene, open_robot(spec.robot or scene.robot, scene, spec.gui), recognizer=recognizer)


def build(spec: PipelineSpec) -> Pipeline:
    """The running pipeline ``spec`` describes; its input opened after the engine, and the engine
    closed again when the input cannot be opened (a bad file, a missing device); its observers
    checked before anything opens, and attached to the engine once the input is open."""
    for observer in spec.observers:
        check_observer(observer)
    engine = build_engine(spec)
    try:
        pipe = _with_input(engine, spec)
    except BaseException:
        engine.close()
        raise
    try:
        run = pipe.observed(spec.title)
        for observer in spec.observers:
            pipe.observers.append(open_observer(observer, run))
    except BaseException:
        pipe.close()
        raise
    engine.observers.extend(pipe.observers)
    return pipe


def _arm_name(spec: PipelineSpec) -> str | None:
    """The arm ``spec`` names: its own, else its robot's; None: the scenario's or the scene's."""
    return spec.arm or (spec.robot.arm if spec.robot is not None else None)


def _arm(spec: PipelineSpec):
    """The arm ``spec`` names, loaded, or None: the scene's."""
    name = _arm_name(spec)
    if name is None:
        return None
    from gesturefsm.robot.armfile import load_arm

    return load_arm(name)


def _scenario(spec: PipelineSpec):
    if isinstance(spec.scenario, (str, Path)):
        from gesturefsm.scenario.spec import load_scenario

        spec.scenario = load_scenario(spec.scenario, _arm_name(spec))
    return spec.scenario


def _with_input(engine: Engine, spec: PipelineSpec) -> Pipeline:
    sc = _scenario(spec)
    source = spec.source
    if source is None and sc is not None:
        op_cfg = dict(sc.operator)
        if spec.seed is not None:
            op_cfg["seed"] = spec.seed
        if spec.skill is not None:
            op_cfg["skill"] = spec.skill
        if "script" in op_cfg:
            from gesturefsm.scenario.operator import Operator, bank_for

            op = Operator(
                op_cfg["script"], sc.scene, op_cfg["skill"], op_cfg["seed"], where=sc.path, bank=bank_for(op_cfg)
            )
            return Pipeline(engine, op.frames_until, lambda: op.done, op, "simulated operator", sc)
        if "recording" in op_cfg:
            from gesturefsm.hand.recording import FrameClock, load_any

            clock = FrameClock(load_any(op_cfg["recording"])[0])
            return Pipeline(engine, clock, lambda: clock.done, None, f"replay {op_cfg['recording']}", sc)
        source = op_cfg["source"]
    if source is None:
        from gesturefsm.scenario.operator import Operator

        op = Operator(DEMO_SCRIPT, engine.scene, "default", spec.seed or 0)
        return Pipeline(engine, op.frames_until, lambda: op.done, op, "synthetic hand (demo operator)")
    src = open_source(source)
    chosen = filter_spec(source.filter, src)
    if chosen is not None:
        engine.use_filter(chosen)
    frames = getattr(src, "frames", None)
    if isinstance(frames, list):  # a recording read whole: timed by its own stamps
        from gesturefsm.hand.recording import FrameClock

        clock = FrameClock(frames)
        return Pipeline(engine, clock, lambda: clock.done, None, source.label, sc, sources=[src], source=source)
    if getattr(src, "live", False) or (spec.paced and source.realtime):
        from gesturefsm.hand.threaded import LiveFrames

        live = LiveFrames(src)
        return Pipeline(engine, live, lambda: False, None, source.label, sc, live=True, source=source)
    from gesturefsm.hand.streamclock import StreamClock

    clock = StreamClock(src)
    return Pipeline(engine, clock, lambda: clock.done, None, source.label, sc, sources=[src], source=source)
