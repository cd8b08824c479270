"""Scenario files (``examples/*.yaml``): scene, behaviour, recognizer, operator, criteria."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from gesturefsm import shipped
from gesturefsm.errors import ConfigError, OptionError, content_errors
from gesturefsm.machine.behaviour import Behaviour, load_behaviour
from gesturefsm.robot.scene import Scene, load_scene
from gesturefsm.scenario.criteria import Criterion, parse_criterion
from gesturefsm.scenario.operator import SKILLS, validate_step
from gesturefsm.registry import did_you_mean
from gesturefsm.yamlio import Collector, Doc, item_line, load_yaml

VERSION = 1
# a scenario file's top-level fields (docs/reference/scenarios.md explains each)
FIELDS = (
    "version",
    "description",
    "scene",
    "behaviour",
    "recognizer",
    "operator",
    "criteria",
    "fail",
    "time_limit",
    "robot",
    "arm",
)


@dataclass
class Scenario:
    """A checked scenario file: its scene, behaviour, operator, success and failure criteria, time limit
    (s), and the trained models and robot backend it names (None: the defaults)."""

    path: str
    description: str
    scene: Scene
    behaviour: Behaviour
    operator: dict  # skill, seed, script or recording
    criteria: list[Criterion]
    failures: list[Criterion]
    time_limit: float
    raw: dict = field(default_factory=dict, repr=False)
    model: str | None = None  # a trained static model, in place of the static rules
    dynamic_model: str | None = None  # a trained dynamic model spotting gestures, in place of the detectors
    robot: object | None = None  # robotspec.RobotSpec: the scenario's robot backend (else the scene's)

    def use_gestures(self, path: str) -> None:
        """Recognise with the gesture file ``path`` (e.g. a person's calibrated copy) in place of the
        behaviour's; it must define the same gestures, since the behaviour's triggers name them."""
        from gesturefsm.recognize.rules.gestureset import load_gestures

        gs = load_gestures(path)
        if set(gs.names) != set(self.behaviour.gestures.names):
            differ = sorted(set(gs.names) ^ set(self.behaviour.gestures.names))
            raise ConfigError(
                f"the gestures differ from the behaviour's {os.path.normpath(self.behaviour.gestures.path)} "
                f"in {', '.join(differ)}",
                str(path),
            )
        self.behaviour.gestures = gs


def _path(doc: Doc, key: str, base: Path, kind: str | None = None, folder: bool = False) -> Path:
    """The file (``folder``: the folder) at ``key``, relative to ``base`` as a shell reads ``../``;
    a field of a shipped ``kind`` (scene, behaviour, model) also takes a shipped name
    (``scene: drawer``)."""
    v = doc.string(key, required=True)
    p = Path(v) if Path(v).is_absolute() else Path(os.path.normpath(base / v))
    if kind is not None:
        p = shipped.reference(v, base, kind)
        if not p.exists():
            raise doc.error(f"{doc.what}.{key}: {shipped.missing(v, p, kind)}", key)
    if not p.exists():
        raise doc.error(f"{doc.what}.{key}: no such file {str(p)!r}", key)
    if p.is_dir() and not folder and kind != "model":  # a model is a folder too (scene: '' is the scenario's own)
        raise doc.error(f"{doc.what}.{key}: {str(p)!r} is a folder, not a file", key)
    return p


def _camera_source(od: Doc, base: Path):
    """``operator: {source: {kind: video, file: F} | {kind: webcam, index: 0}, ...camera geometry}``
    as a :class:`~gesturefsm.hand.source.SourceSpec` (a webcam lost is reopened)."""
    from gesturefsm.hand.camera import CameraConfig, PLACEMENTS
    from gesturefsm.hand.source import SourceSpec

    sd = od.sub("source", "operator.source")
    sd.check_keys(
        ["kind", "file", "index", "placement", "mirrored", "hand_size_m", "hfov_deg", "width", "mp_model", "complexity"]
    )
    from gesturefsm.hand.source import camera_sources

    kind = sd.string("kind", required=True)
    cameras = camera_sources()  # the sources a scenario's operator.source names (a recording: operator.recording)
    if kind not in cameras:
        hint = did_you_mean(kind, cameras)
        raise sd.error(f"operator.source.kind must be one of {', '.join(cameras)}, got {kind!r}{hint}", "kind")
    out: dict = {"kind": kind}
    if kind == "video":
        out["file"] = str(_path(sd, "file", base))
    elif sd.has("file"):
        raise sd.error("operator.source: a webcam takes an index, not a file", "file")
    else:
        out["index"] = int(sd.number("index", 0, min=0, max=63))
    geometry = {
        "placement": sd.string("placement", "desk", choices=tuple(PLACEMENTS)),
        "mirrored": sd.boolean("mirrored", False),
    }
    if sd.has("hand_size_m"):
        geometry["hand_size_m"] = sd.number("hand_size_m", min=0.03, max=0.3)
    if sd.has("hfov_deg"):
        geometry["hfov_deg"] = sd.number("hfov_deg", min=10.0, max=170.0)
    out["camera"] = CameraConfig(**geometry)
    out["width"] = int(sd.number("width", 640, min=64, max=4096))
    out["model"] = str(_path(sd, "mp_model", base)) if sd.has("mp_model") else None
    complexity = sd.number("complexity", 1)
    if complexity not in (0, 1):
        raise sd.error(f"operator.source.complexity must be 0 (lite) or 1 (full), got {complexity:g}", "complexity")
    out["complexity"] = int(complexity)
    return SourceSpec(
        name=kind,
        file=out.get("file"),
        index=out.get("index", 0),
        reconnect=kind == "webcam",
        camera=out["camera"],
        model=out["model"],
        width=out["width"],
        complexity=out["complexity"],
    )


def scenario_arm(top: Doc, arm: str | None):
    """The arm a scenario runs: ``arm`` (the caller's, e.g. ``--arm``), else its ``arm:``, else
    its robot's ``arm:``; None where none says (the scene's robot, else the default arm)."""
    from gesturefsm.robot.armfile import load_arm
    from gesturefsm.robot.robotspec import arm_value

    if arm is not None:
        return load_arm(arm)
    if top.has("arm"):
        return load_arm(arm_value(top.get("arm"), top.file, top))
    robot = top.get("robot")
    if isinstance(robot, dict) and "arm" in robot:
        return load_arm(arm_value(robot["arm"], top.file, Doc(robot, top.file, "scenario.robot", top.line_of("robot"))))
    return None


@content_errors(file_arg=1)
def parse_scenario(data, file: str, arm: str | None = None) -> Scenario:
    """A :class:`Scenario` from YAML data, its files loaded relative to ``file`` and its scene
    fitted to its arm (``arm``, a shipped name or an arm file, in place of the scenario's); a
    bad field is a :class:`ConfigError` at its line, several are
    :class:`~gesturefsm.yamlio.Problems` (each step and criterion is read past a bad one)."""
    base = Path(file).parent
    top = Doc(data, file, "scenario", 1)
    found = Collector()
    with found.part():
        _check_top(top)
    scene = behaviour = None
    with found.part():
        scene = load_scene(_path(top, "scene", base, "scene"), scenario_arm(top, arm))
    with found.part():
        behaviour_path = _path(top, "behaviour", base, "behaviour")
        if scene is not None:  # a behaviour's names resolve against the scenario's scene
            behaviour = load_behaviour(behaviour_path, scene)
    if scene is None or behaviour is None:  # everything below names the scene's objects
        found.check()
    sc = None
    with found.part():  # a part the rest raises on directly still comes after those gathered
        sc = _parse_rest(top, file, base, scene, behaviour, data, found)
    found.check()
    return sc


def _check_top(top: Doc) -> None:
    top.check_keys(FIELDS)
    top.check_version(VERSION)


def _parse_rest(
    top: Doc, file: str, base: Path, scene: Scene, behaviour: Behaviour, data, found: Collector
) -> Scenario:
    rec = top.get("recognizer", "deterministic")
    model_dir = dynamic_dir = None
    if isinstance(rec, dict):
        rd = Doc(rec, file, "scenario.recognizer", top.line)
        rd.check_keys(["model", "dynamic"])
        if not (rd.has("model") or rd.has("dynamic")):
            raise rd.error("scenario.recognizer: give model (static) and/or dynamic (a trained model folder)")
        from gesturefsm.recognize.dynamic import formats as dynamicformats
        from gesturefsm.recognize.static import model as staticmodel

        if rd.has("model"):
            model_dir = _path(rd, "model", base, "model")
            staticmodel.load(model_dir)  # a broken model fails here, with its reason
        if rd.has("dynamic"):
            dynamic_dir = _path(rd, "dynamic", base, "model")
            dyn = dynamicformats.load(dynamic_dir)
            unused = sorted(set(dyn.classes) - set(behaviour.gestures.names))
            if unused:
                raise rd.error(
                    f"scenario.recognizer.dynamic: the model's gestures {', '.join(unused)} are not "
                    f"in the gesture file {behaviour.gestures.path}",
                    "dynamic",
                )
    elif rec != "deterministic":
        raise top.error(
            "scenario.recognizer: deterministic, or {model: MODEL_DIR, dynamic: MODEL_DIR} "
            "(trained static and/or dynamic models)",
            "recognizer",
        )
    od = top.sub("operator")
    od.check_keys(["skill", "seed", "script", "recording", "source", "hands", "hands_labels", "hands_user"])
    if sum(od.has(k) for k in ("script", "recording", "source")) != 1:
        raise od.error(
            "operator: give one of script (synthetic hand), recording (to replay) or source (a video or a webcam)"
        )
    op = {"skill": od.string("skill", "default", choices=SKILLS), "seed": int(od.number("seed", 0, min=0))}
    if od.has("hands"):  # real recorded hands for the operator's poses
        if not od.has("script"):
            raise od.error("operator.hands: real hands perform a script, not a recording or a camera", "hands")
        op["hands"] = str(_path(od, "hands", base, folder=True))
        op["hands_labels"] = str(_path(od, "hands_labels", base)) if od.has("hands_labels") else None
        op["hands_user"] = od.string("hands_user") if od.has("hands_user") else None
    elif od.has("hands_labels") or od.has("hands_user"):
        raise od.error("operator.hands_labels / hands_user need operator.hands (a folder of recorded hands)")
    if od.has("source"):
        op["source"] = _camera_source(od, base)
    elif od.has("script"):
        where = file
        op["script"] = []
        for s in od.list("script", required=True):
            with found.part():
                op["script"].append(validate_step(s, scene, where))
        if not od.list("script"):
            raise od.error("operator.script is empty")
        if op.get("hands"):  # a bad folder or label map fails here, naming its line
            from gesturefsm.scenario.operator import bank_for, check_bank_covers

            try:
                check_bank_covers(bank_for(op), op["script"], op["hands"])
            except OptionError as e:
                raise od.error(f"operator.{e.option}: {e.message}", e.option) from None
    else:
        op["recording"] = str(_path(od, "recording", base))
    crit, fails = [], []
    items = top.list("criteria", required=True)
    for i, c in enumerate(items):
        with found.part():
            crit.append(parse_criterion(c, file, item_line(items, i, top.line), scene, behaviour, "criterion"))
    if not top.list("criteria"):
        raise top.error("scenario: no criteria: a run must be able to fail")
    items = top.list("fail")
    for i, c in enumerate(items):
        with found.part():
            fails.append(parse_criterion(c, file, item_line(items, i, top.line), scene, behaviour, "failure"))
    robot = scene.robot
    if top.has("robot"):
        from gesturefsm.robot.robotspec import parse_robot

        robot = parse_robot(top.get("robot"), file, top.line_of("robot"), "scenario.robot")
    return Scenario(
        file,
        top.string("description", ""),
        scene,
        behaviour,
        op,
        crit,
        fails,
        top.number("time_limit", 120.0, min=1.0, max=3600.0),
        data,
        str(model_dir) if model_dir else None,
        str(dynamic_dir) if dynamic_dir else None,
        robot,
    )


@content_errors()
def load_scenario(path: str | Path, arm: str | None = None) -> Scenario:
    """The scenario in a YAML file, run by ``arm`` (a shipped name or an arm file; None: the
    scenario's own); a missing or bad file is a :class:`ConfigError`."""
    path = Path(path)
    if not path.exists():
        raise ConfigError("no such scenario file", str(path))
    return parse_scenario(load_yaml(path), str(path), arm)
