"""The arm as the controller and the engine see it, whatever drives it.

:class:`Arm` is deliberately small, in the spirit of a Gymnasium environment: reset (honouring a
seed), step one control period towards joint targets, read the joints and the tool pose, switch
the tool, pause, and collect the arm's own events. Everything about the objects on the table (what
the tool holds, where a box is, how often a button was pressed) is the task world's
(:mod:`gesturefsm.robot.world`), which a simulation simulates and a real arm gets from perception.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from gesturefsm.robot.model import ArmModel

# events an arm may report (the machine's robot.<event> triggers)
STATE_STALE = "stale"  # the joint state stopped coming: the arm holds, commands stop
STATE_BACK = "recovered"  # it came back: the command restarts from the measured joints
STATE_FAULT = "fault"  # an implausible joint state was refused: the arm holds ("fault: <what>")


@runtime_checkable
class Arm(Protocol):
    """What every arm offers (see :class:`gesturefsm.robot.sim.Simulation` and
    :class:`gesturefsm.robot.ros2.backend.Ros2Arm`)."""

    realtime: bool  # True when the arm runs on the wall clock: the loop must be paced
    model: ArmModel  # its URDF, joints, limits and tool

    @property
    def period(self) -> float:
        """The control period (s): one :meth:`step`."""

    @property
    def time(self) -> float:
        """Seconds of control time since the last reset."""

    @property
    def stale(self) -> bool:
        """True while the arm's state is too old to command it."""

    def reset(self, seed: int | None = None, q: np.ndarray | None = None) -> None:
        """Back to the start (a real arm: re-read where it is; it cannot be moved by reset)."""

    def step(self, q_target: np.ndarray) -> None:
        """One control period with the arm servoing to ``q_target`` (one a joint of :attr:`model`, rad)."""

    def q(self) -> np.ndarray:
        """The measured joints (rad)."""

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Tool tip position and orientation (xyzw) in the base frame."""

    def set_tool(self, on: bool) -> None:
        """Switch the tool (suction, gripper) on or off."""

    def pause(self, reason: str | None) -> None:
        """Stop commanding the arm (the hand is lost, e-stop) until called with None."""

    def take_resync(self) -> bool:
        """True once after commands may restart: the caller restarts from :meth:`q`."""

    def events(self) -> list[str]:
        """The arm's own events since the last call (``stale``, ``recovered``, ``fault: ...``)."""

    def close(self) -> None:
        """Release the simulator or the connection."""
