"""The robot as the controller, the machine and the scenario runner see it, whatever it is.

One protocol, :class:`Robot`: reset (honouring a seed), command joints one control
period at a time, read the joints and the tool pose, switch the tool, read the
contacts and the scene's objects, and collect the robot's own events. The
pybullet simulation is one backend (``sim``, the default); a ROS 2 arm over Zenoh
is another (``ros2``). A scene or scenario picks one with ``robot: {backend: ...}``.

A backend without physics (a real arm) cannot see everything the simulator can:
:meth:`Robot.observes` says which objects' states are measured live, and
:meth:`Robot.contacts` returns None when nothing reports contacts. Criteria that
need what is not observed say they cannot be checked, rather than pass.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, runtime_checkable
from collections.abc import Callable

import numpy as np

from gesturefsm.registry import Registry
from gesturefsm.robot.scene import Scene

# events a backend may report (the machine's robot.<event> triggers)
STATE_STALE = "stale"  # the joint state stopped coming: the robot holds, commands stop
STATE_BACK = "recovered"  # it came back: the command restarts from the measured joints
STATE_FAULT = "fault"  # an implausible joint state was refused: the robot holds ("fault: <what>")


@dataclass
class Hold:
    """What the tool holds: an object, and for a drawer the socket it pulls."""

    name: str
    socket: tuple[str, int] | None = None


@runtime_checkable
class Robot(Protocol):
    """What every backend offers (see :class:`gesturefsm.robot.sim.Simulation`)."""

    scene: Scene
    hold: Hold | None  # what the tool holds, None when nothing
    physics: bool  # True when contacts and object states are simulated, not measured
    realtime: bool  # True when the robot runs on the wall clock: the loop must be paced

    @property
    def period(self) -> float:
        """The control period (s): one :meth:`step`."""

    @property
    def time(self) -> float:
        """Seconds of control time since the last reset."""

    def reset(self, seed: int | None = None, q: np.ndarray | None = None) -> None:
        """Back to the start (a real arm: re-read where it is; it cannot be moved by reset)."""

    def step(self, q_target: np.ndarray) -> None:
        """One control period with the arm servoing to ``q_target`` (7 joints, rad)."""

    def q(self) -> np.ndarray:
        """The measured joints (rad)."""

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Tool tip position and orientation (xyzw) in the base frame."""

    def attach(self) -> str | None:
        """Tool on: hold the object in whose zone the tool is. Returns its name, or None."""

    def release(self) -> str | None:
        """Tool off. Returns what it held, or None."""

    def contacts(self) -> list[tuple[str, str]] | None:
        """Robot links touching what they should not, since the last call; None: not observed."""

    def nearest_object(self) -> tuple[str | None, float, int | None]:
        """The object whose action point is nearest the tool tip: (name, distance, socket)."""

    def zone_of(self, name: str) -> float:
        """The action zone radius of an object (m)."""

    def box_position(self, name: str) -> np.ndarray:
        """Where a box is: measured when :meth:`observes` it, else the scene's position."""

    def socket_opening(self, drawer: str, k: int) -> float:
        """How far socket ``k`` of a drawer is open (m): measured, or the scene's 0."""

    def clicks(self, name: str) -> int:
        """How often a button was pressed since the reset (0 when not observed)."""

    def observes(self, name: str) -> bool:
        """True when this object's state is known live (simulated or measured)."""

    def pause(self, reason: str | None) -> None:
        """Stop commanding the arm (the hand is lost, e-stop) until called with None."""

    @property
    def stale(self) -> bool:
        """True while the arm's state is too old to command it."""

    def take_resync(self) -> bool:
        """True once after commands may restart: the caller restarts from :meth:`q`."""

    def events(self) -> list[str]:
        """The robot's own events since the last call (``stale``, ``recovered``)."""

    def close(self) -> None:
        """Release the simulator or the connection."""


@dataclass
class RobotSpec:
    """Which backend, with its options, and where that was said (for errors)."""

    backend: str = "sim"
    options: dict = field(default_factory=dict)
    file: str | None = None
    line: int | None = None


@dataclass
class Backend:
    """A registered backend: ``check(spec)`` validates its options (no connection made);
    ``open(spec, scene, gui)`` makes the robot."""

    check: Callable[[RobotSpec], object]
    open: Callable[[RobotSpec, Scene, bool], Robot]
    doc: str = ""


ROBOTS: Registry[Backend] = Registry("robot backend")


def _check_sim(spec: RobotSpec) -> None:
    if spec.options:
        from gesturefsm.errors import ConfigError

        raise ConfigError(
            f"robot: the sim backend takes no options, got {', '.join(map(str, spec.options))}", spec.file, spec.line
        )


def _open_sim(spec: RobotSpec, scene: Scene, gui: bool) -> Robot:
    from gesturefsm.robot.sim import Simulation

    return Simulation(scene, gui=gui)


def _check_ros2(spec: RobotSpec):
    from gesturefsm.robot.ros2.config import parse_config

    return parse_config(spec.options, spec.file or "<robot>", spec.line)


def _open_ros2(spec: RobotSpec, scene: Scene, gui: bool) -> Robot:
    from gesturefsm.robot.ros2.backend import Ros2Robot

    return Ros2Robot(scene, _check_ros2(spec))


ROBOTS.register("sim", Backend(_check_sim, _open_sim, "the pybullet simulation (default)"))
ROBOTS.register("ros2", Backend(_check_ros2, _open_ros2, "a ROS 2 arm over Zenoh (the ros2 extra)"))


def parse_robot(value, file: str, line: int | None, what: str = "robot") -> RobotSpec:
    """``robot: {backend: NAME, config: FILE, ...options}`` from a scene or scenario; the
    options (from FILE, overridden by those given here) are checked, no connection made."""
    from gesturefsm.yamlio import Doc

    d = Doc(value, file, what, line)
    name = d.string("backend", "sim")
    if name not in ROBOTS:
        raise d.error(f"{what}.backend: {ROBOTS.unknown_message(name)}", "backend")
    opts = {k: d.get(k) for k in d.keys() if k not in ("backend", "config")}
    if d.has("config"):
        cfg = d.get("config")
        if not isinstance(cfg, str):
            raise d.error(f"{what}.config must be a file name, got {cfg!r}", "config")
        p = Path(cfg) if Path(cfg).is_absolute() else Path(file).parent / cfg
        if not p.exists():
            raise d.error(f"{what}.config: no such file {str(p)!r}", "config")
        return _spec_from_file(name, p, opts)
    spec = RobotSpec(name, opts, file, d.line)
    ROBOTS.get(name).check(spec)
    return spec


def _spec_from_file(name: str, path: Path, overrides: dict) -> RobotSpec:
    from gesturefsm.errors import ConfigError
    from gesturefsm.yamlio import kind_name, load_yaml

    data = load_yaml(path)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"a {name} robot configuration must be a mapping, got {kind_name(data)}", str(path), 1)
    spec = RobotSpec(name, {**data, **overrides}, str(path), 1)
    ROBOTS.get(name).check(spec)
    return spec


def robot_from_cli(text: str) -> RobotSpec:
    """``--robot sim``, ``--robot ros2`` or ``--robot ros2:CONFIG.yaml`` (relative to here)."""
    from gesturefsm.errors import ConfigError, OptionError

    name, _, cfg = text.partition(":")
    if name not in ROBOTS:
        raise OptionError("robot", ROBOTS.unknown_message(name))
    if cfg:
        if not Path(cfg).exists():
            raise ConfigError("no such robot configuration file", cfg)
        return _spec_from_file(name, Path(cfg), {})
    spec = RobotSpec(name, {}, "--robot", None)
    ROBOTS.get(name).check(spec)
    return spec


def open_robot(spec: RobotSpec | None, scene: Scene, gui: bool = False) -> Robot:
    """The robot a spec names, for ``scene`` (the sim when ``spec`` is None)."""
    spec = spec or RobotSpec()
    return ROBOTS.get(spec.backend).open(spec, scene, gui)


def nearest_object(
    scene: Scene,
    tip: np.ndarray,
    box_position: Callable[[str], np.ndarray],
    socket_opening: Callable[[str, int], float],
) -> tuple[str | None, float, int | None]:
    """The object whose action point (a box's top, a socket's handle, a button's cap) is
    nearest ``tip``: (name, distance, socket index or None)."""
    best: tuple[str | None, float, int | None] = (None, float("inf"), None)
    for box in scene.boxes:
        d = float(np.linalg.norm(tip - (box_position(box.name) + np.array([0, 0, box.size[2] / 2]))))
        if d < best[1]:
            best = (box.name, d, None)
    for dr in scene.drawers:
        for k in range(dr.sockets):
            d = float(np.linalg.norm(tip - dr.handle_point(k, socket_opening(dr.name, k))))
            if d < best[1]:
                best = (dr.name, d, k)
    for b in scene.buttons:
        d = float(np.linalg.norm(tip - b.action_point))
        if d < best[1]:
            best = (b.name, d, None)
    return best


def cannot_check(robot: Robot, what: str) -> str:
    """The reason a criterion cannot be checked on ``robot`` (for its outcome)."""
    kind = "no physics" if not robot.physics else "not observed"
    return f"cannot be checked: {what} is not observed by this robot backend ({kind})"
