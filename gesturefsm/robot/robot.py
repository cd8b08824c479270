"""A robot as a run holds it: an arm, the task world around it, and what it can draw; and
:func:`open_robot`, the one place a :class:`~gesturefsm.robot.robotspec.RobotSpec` becomes one.

A backend opens a :class:`Robot`: its :class:`~gesturefsm.robot.arm.Arm` and its
:class:`~gesturefsm.robot.world.TaskWorld`, which may be one object (a simulation simulates both)
or two (a real arm and what its perception reports). Drawing the scene is a capability some
backends have (the simulation) and others do not (a real arm): the UI asks :attr:`Robot.renderer`
or :attr:`Robot.picture` and gets None, rather than probing the backend for attributes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gesturefsm.robot.arm import Arm
from gesturefsm.robot.robotspec import RobotSpec, backend
from gesturefsm.robot.scene import Scene
from gesturefsm.robot.world import TaskWorld


@dataclass
class Robot:
    """An arm and its task world. ``renderer()`` gives the scene's camera view drawn in a process
    of its own (the dashboard's robot view), ``picture(camera)`` one image now (a run's video);
    each None where the backend cannot draw its scene."""

    arm: Arm
    world: TaskWorld
    renderer: Callable[[], object] | None = None
    picture: Callable[[object], np.ndarray] | None = None
    backend: str = ""

    def close(self) -> None:
        """Close the arm, then the world where it is a part of its own."""
        self.arm.close()
        if self.world is not self.arm:
            close = getattr(self.world, "close", None)  # a perception link of its own, where there is one
            if close is not None:
                close()


def as_robot(robot: Robot | object) -> Robot:
    """``robot`` as a :class:`Robot`: one already, or one object that is both the arm and the
    world (a :class:`~gesturefsm.robot.sim.Simulation` made in code)."""
    if isinstance(robot, Robot):
        return robot
    if not (isinstance(robot, Arm) and isinstance(robot, TaskWorld)):
        raise TypeError(f"a robot is a Robot, or one object that is both an Arm and a TaskWorld; got {robot!r}")
    return Robot(robot, robot, getattr(robot, "renderer", None), getattr(robot, "picture", None))


def open_robot(spec: RobotSpec | None, scene: Scene, gui: bool = False) -> Robot:
    """The robot a spec names, for ``scene`` (the sim when ``spec`` is None), opened by its
    registered backend."""
    spec = spec or RobotSpec()
    return backend(spec.backend).open(spec, scene, gui)
