"""``gesturefsm check``: which kind of YAML file (or model folder) a path is, and whether it is valid."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from gesturefsm.errors import ConfigError, content_errors
from gesturefsm.yamlio import KEY_LINES, LINE, Problems, load_yaml


def check_file(path: str | Path) -> str:
    """Validate one file and return its kind; raise :class:`ConfigError` at a problem
    (:class:`~gesturefsm.yamlio.Problems` for several)."""
    return check_file_warned(path)[0]


@content_errors()
def check_file_warned(path: str | Path) -> tuple[str, list[str]]:
    """Validate one file: its kind and what is valid but likely a mistake (``file:line: warning: ...``)."""
    from gesturefsm.recognize.rules.gestureset import parse_gestures

    from gesturefsm.robot.scene import parse_scene

    if Path(path).is_dir():
        return _check_model(path), []
    data = load_yaml(path)
    keys = set(data) if isinstance(data, dict) else set()
    if {"static", "dynamic", "values", "latches"} & keys:
        parse_gestures(data, str(path))
        return "gestures", []
    if {"table", "boxes", "drawers", "buttons"} & keys:
        return "scene", scene_warnings(parse_scene(data, str(path)), data, str(path))
    if {"states", "transitions"} & keys:
        from gesturefsm.machine.behaviour import parse_behaviour

        return "behaviour", parse_behaviour(data, str(path)).warnings
    if {"operator", "criteria"} & keys:
        from gesturefsm.scenario.spec import parse_scenario

        parse_scenario(data, str(path))
        return "scenario", []
    if keys - {KEY_LINES, LINE} == {"mapping"}:  # the dashboard's saved mapping.yaml: a scene's mapping: block
        from gesturefsm.robot.mapping import parse_mapping

        parse_mapping(data["mapping"], str(path), 1)
        return "mapping", []
    if {"urdf", "end_effector"} & keys:  # arms/*.yaml: an arm from its URDF
        from gesturefsm.robot.armfile import parse_arm

        parse_arm(data, str(path))
        return "arm", []
    if {"endpoint", "topics", "joints"} & keys:  # robots/*.yaml: how to reach a ROS 2 arm
        from gesturefsm.robot.ros2.config import parse_config

        from gesturefsm.yamlio import Doc

        doc = Doc(data, str(path), "robot (ros2)", 1)
        return "ros2 robot", ros2_warnings(parse_config(data, str(path)), f"{path}:{doc.line_of('listen') or 1}")
    from gesturefsm.yamlio import strip_lines

    from gesturefsm.recognize.rules.gestureset import load_gestures

    # dataset label -> a gesture of the shipped set or none (anything else: nothing we know)
    plain = strip_lines(data) if isinstance(data, dict) else None
    known = set(load_gestures().names) | {"none"}
    if plain and all(isinstance(v, str) and v in known for v in plain.values()):
        from gesturefsm.hand.dataset import load_label_map

        load_label_map(path)
        return "label map", []
    raise ConfigError(
        "not a file gesturefsm knows: a gesture file has static:, dynamic: or values:; a scene table:, "
        "boxes:, drawers: or buttons:; a behaviour states:; a scenario operator: and criteria:; "
        "a mapping block mapping:; an arm urdf: and end_effector:; a ROS 2 robot endpoint:, topics: or joints:; "
        "a label map label: gesture",
        str(path),
        1,
    )


@dataclass
class Checked:
    """One file or model folder checked: its kind, or the problem found."""

    path: str
    kind: str | None = None
    error: str | None = None
    warnings: list[str] = field(default_factory=list)


def check_paths(paths: list[str | Path]) -> list[Checked]:
    """Check every path: files as :func:`check_file`, model folders (those with a card), and
    every YAML file under other folders. Every problem is kept, one entry each: one bad file, or
    one bad part of a file, hides none."""
    from gesturefsm.errors import GesturefsmError
    from gesturefsm.recognize.modelcard import CARD

    out: list[Checked] = []
    for raw in paths:
        path = Path(raw)
        if path.is_dir() and not (path / CARD).exists():
            files = sorted(p for p in path.rglob("*") if p.suffix in (".yaml", ".yml") and p.is_file())
            models = sorted(p.parent for p in path.rglob(CARD))
            if not files and not models:
                out.append(Checked(str(path), error=f"{path}: no YAML files or model folders under it"))
            targets = [*files, *models]
        elif not path.exists():
            out.append(Checked(str(path), error=f"{path}: no such file or folder"))
            continue
        else:
            targets = [path]
        for t in targets:
            try:
                kind, warnings = check_file_warned(t)
                out.append(Checked(str(t), kind, warnings=warnings))
            except Problems as e:
                out.extend(Checked(str(t), error=str(one)) for one in e.errors)
            except GesturefsmError as e:
                out.append(Checked(str(t), error=str(e)))
    return out


def _check_model(path: str | Path) -> str:
    """A model folder: loaded exactly as a scenario or ``eval`` would (card, checksum, shapes)."""
    from gesturefsm.recognize.dynamic import formats as dynamicformats
    from gesturefsm.recognize.static import model as staticmodel

    if dynamicformats.is_dynamic(path):
        dynamicformats.load(path)
        return "dynamic model"
    staticmodel.load(path)
    return "static model"


def ros2_warnings(cfg, where: str) -> list[str]:
    """What is valid in a ROS 2 robot file but likely a mistake: listening beyond loopback with no
    security (anyone who reaches that interface may command the arm), or a user and password with
    no dictionary_file on a side that listens (it then refuses everyone, as "nothing answered")."""
    out = []
    sec = cfg.security
    open_to = [e for e in cfg.listen if not any(h in e for h in ("/127.", "/localhost:", "/[::1]:"))]
    if open_to and sec.user is None and not sec.tls:
        out.append(
            f"{where}: warning: listen: {', '.join(open_to)} is beyond loopback with no security: whoever reaches it "
            "may command the arm (add security: user and password, or tls)"
        )
    if sec.user is not None and sec.dictionary_file is None and cfg.listen:
        out.append(
            f"{where}: warning: security: a user and password but no dictionary_file: the side that listens "
            "refuses everyone (its dictionary_file lists who may connect)"
        )
    return out


def scene_warnings(scene, data: dict, path: str) -> list[str]:
    """What is valid in a scene but likely a mistake, at each box's line: a box inside or under the
    table, two boxes in one place, a box beyond the reach of the arm the scene is fitted to."""
    import numpy as np

    from gesturefsm.robot.armfile import default_arm
    from gesturefsm.robot.armfit import arm_reach
    from gesturefsm.yamlio import LINE

    items = data.get("boxes") or []
    lines = [item.get(LINE, 1) if isinstance(item, dict) else 1 for item in items]
    top = float(scene.table.center[2] + scene.table.size[2] / 2)
    reach = arm_reach(scene.arm or default_arm())
    out = []
    for i, b in enumerate(scene.boxes):
        where = f"{path}:{lines[i] if i < len(lines) else 1}: warning: box {b.name}"
        bottom = float(b.position[2] - b.size[2] / 2)
        if bottom < top - 0.005:
            out.append(
                f"{where} reaches {top - bottom:.3f} m into the table (its bottom at z {bottom:.3f}, the top at {top:.3f})"
            )
        far = float(np.hypot(b.position[0], b.position[1]))
        if far > reach:
            out.append(f"{where} is {far:.2f} m from the base, beyond the arm's reach of {reach:.2f} m")
        for other in scene.boxes[:i]:
            if (np.abs(b.position - other.position) < (b.size + other.size) / 2).all():
                out.append(f"{where} overlaps box {other.name}")
    return out
