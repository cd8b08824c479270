"""The robot panel: where the tool is, where it is asked to go, and how the IK fares."""

from __future__ import annotations

from gesturefsm.ui.live import Snapshot
from gesturefsm.ui.widgets.panel import Panel


def _xyz(v) -> str:
    return " ".join(f"{c:+.3f}" for c in v)


class RobotPanel(Panel):
    """Tool and target (m, the base frame), the IK's status, manipulability and solve time."""

    ID = "robot"

    def draw(self, snap: Snapshot) -> str:
        """Three lines: tool, target, IK."""
        t = snap.tick
        ik_ms = "" if self.stable else f", {snap.ik_ms:.2f} ms"
        return (
            f"tool   {_xyz(t.tool)} m\ntarget {_xyz(t.target)} m\n"
            f"IK {t.status}, manip. {snap.manipulability:.3f}{ik_ms}"
        )


PANEL = RobotPanel
