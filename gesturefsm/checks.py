"""``gesturefsm check``: which kind of YAML file (or model folder) a path is, and whether it is valid."""

from __future__ import annotations

from pathlib import Path

from gesturefsm.errors import ConfigError, content_errors
from gesturefsm.yamlio import load_yaml


@content_errors()
def check_file(path: str | Path) -> str:
    """Validate one file and return its kind; raise :class:`ConfigError` at the first problem."""
    from gesturefsm.recognize.gestureset import parse_gestures

    from gesturefsm.robot.scene import parse_scene

    if Path(path).is_dir():
        return _check_model(path)
    data = load_yaml(path)
    keys = set(data) if isinstance(data, dict) else set()
    if {"static", "dynamic", "values", "latches"} & keys:
        parse_gestures(data, str(path))
        return "gestures"
    if {"table", "boxes", "drawers", "buttons"} & keys:
        parse_scene(data, str(path))
        return "scene"
    if {"states", "transitions"} & keys:
        from gesturefsm.machine.behaviour import parse_behaviour

        parse_behaviour(data, str(path))
        return "behaviour"
    if {"operator", "criteria"} & keys:
        from gesturefsm.scenario.spec import parse_scenario

        parse_scenario(data, str(path))
        return "scenario"
    raise ConfigError("not a file gesturefsm knows: a gesture file has static:, dynamic: or values:; a scene table:, "
                      "boxes:, drawers: or buttons:; a behaviour states:; a scenario operator: and criteria:",
                      str(path), 1)


def _check_model(path: str | Path) -> str:
    """A model folder: loaded exactly as a scenario or ``eval`` would (card, checksum, shapes)."""
    from gesturefsm.recognize import dynamicmodel, modelcard, staticmodel

    if dynamicmodel.is_dynamic(path):
        dynamicmodel.load(path)
        return "dynamic model"
    staticmodel.load(path)
    return "static model"
