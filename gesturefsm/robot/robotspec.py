"""Robot backends by name: which one a scene, a scenario or ``--robot`` asks for, with its options.

Each backend is a :class:`Backend` that a module offers and an entry point of
``gesturefsm.backends`` names: ``check(spec)`` validates its options (no connection made) and
``open(spec, scene, gui)`` makes the :class:`~gesturefsm.robot.robot.Robot`
(:func:`gesturefsm.robot.robot.open_robot` calls it). A new backend, gesturefsm's or a plugin's,
is one module and one entry point; none is imported until it is used. The pybullet simulation is ``sim`` (the default); a ROS 2 arm over Zenoh is
``ros2``. Reading a spec needs no backend opened, so a scene file can name its robot.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gesturefsm.registry import Registry


@dataclass
class RobotSpec:
    """Which backend, with its options, and where that was said (for errors)."""

    backend: str = "sim"
    options: dict = field(default_factory=dict)
    file: str | None = None
    line: int | None = None
    arm: str | None = None  # a shipped arm's name or an arm file (relative paths already resolved)


def arm_value(value, file: str | None, where) -> str:
    """An ``arm:`` field's value: a shipped arm's name, or an arm file relative to ``file``'s
    folder; checked (the arm file loaded), or a :class:`ConfigError` at ``where``'s line."""
    from gesturefsm.errors import ConfigError
    from gesturefsm.robot.armfile import load_arm, shipped_arms

    if not isinstance(value, str) or not value:
        raise where.error(f"arm must be a shipped arm's name or an arm file, got {value!r}", "arm")
    if value not in shipped_arms() and file is not None and not Path(value).is_absolute():
        value = str(Path(file).parent / value)
    try:
        load_arm(value)
    except ConfigError as e:
        if e.file is None:  # a name that is no shipped arm: say so at the field
            raise where.error(f"arm: {e.message}", "arm") from None
        raise
    return value


@dataclass
class Backend:
    """A registered backend: ``check(spec)`` validates its options (no connection made);
    ``open(spec, scene, gui)`` makes the :class:`~gesturefsm.robot.robot.Robot` for a
    :class:`~gesturefsm.robot.scene.Scene` (typed loosely here: scenes name their robot)."""

    check: Callable[[RobotSpec], object]
    open: Callable[[RobotSpec, Any, bool], Any]
    doc: str = ""


# the entry points of ``gesturefsm.backends``: a new backend is one module offering a Backend
# and its entry point (gesturefsm's own are in its pyproject.toml)
ROBOTS: Registry[Backend] = Registry("robot backend", "gesturefsm.backends")


def robots() -> Registry[Backend]:
    """:data:`ROBOTS`: every backend by name (none of them imported until it is used)."""
    return ROBOTS


def backend(name: str) -> Backend:
    """The backend registered as ``name``; else a :class:`~gesturefsm.errors.RegistryError`
    naming the closest backend and every known one."""
    return robots().get(name)


def parse_robot(value, file: str, line: int | None, what: str = "robot") -> RobotSpec:
    """``robot: {backend: NAME, config: FILE, ...options}`` from a scene or scenario; the
    options (from FILE, overridden by those given here) are checked, no connection made."""
    from gesturefsm.yamlio import Doc

    d = Doc(value, file, what, line)
    name = d.string("backend", "sim")
    if name not in robots():
        raise d.error(f"{what}.backend: {ROBOTS.unknown_message(name)}", "backend")
    opts = {k: d.get(k) for k in d.keys() if k not in ("backend", "config", "arm")}
    arm = arm_value(d.get("arm"), file, d) if d.has("arm") else None
    if d.has("config"):
        cfg = d.get("config")
        if not isinstance(cfg, str):
            raise d.error(f"{what}.config must be a file name, got {cfg!r}", "config")
        p = Path(cfg) if Path(cfg).is_absolute() else Path(file).parent / cfg
        if not p.exists():
            raise d.error(f"{what}.config: no such file {str(p)!r}", "config")
        spec = _spec_from_file(name, p, opts)
        spec.arm = arm or spec.arm
        return spec
    spec = RobotSpec(name, opts, file, d.line, arm)
    backend(name).check(spec)
    return spec


def _spec_from_file(name: str, path: Path, overrides: dict) -> RobotSpec:
    from gesturefsm.errors import ConfigError
    from gesturefsm.yamlio import kind_name, load_yaml

    data = load_yaml(path)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"a {name} robot configuration must be a mapping, got {kind_name(data)}", str(path), 1)
    from gesturefsm.yamlio import Doc

    merged = {**data, **overrides}
    arm = arm_value(merged.pop("arm"), str(path), Doc(data, str(path), "robot", 1)) if "arm" in merged else None
    spec = RobotSpec(name, merged, str(path), 1, arm)
    backend(name).check(spec)
    return spec


def robot_from_cli(text: str) -> RobotSpec:
    """``--robot sim``, ``--robot ros2`` or ``--robot ros2:CONFIG.yaml`` (relative to here)."""
    from gesturefsm.errors import ConfigError, OptionError

    name, _, cfg = text.partition(":")
    if name not in robots():
        raise OptionError("robot", ROBOTS.unknown_message(name))
    if cfg:
        if not Path(cfg).exists():
            raise ConfigError("no such robot configuration file", cfg)
        return _spec_from_file(name, Path(cfg), {})
    spec = RobotSpec(name, {}, "--robot", None)
    backend(name).check(spec)
    return spec
