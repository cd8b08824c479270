"""The joints panel: each joint between its limits."""

from __future__ import annotations

from gesturefsm.ui.live import Snapshot
from gesturefsm.ui.panels import joint_bars
from gesturefsm.ui.widgets.panel import Panel


class JointsPanel(Panel):
    """One bar a joint, its angle in degrees: a joint near its limit shows at a bar's end."""

    ID = "joints"

    def draw(self, snap: Snapshot) -> str:
        """The seven bars, as wide as the panel allows (at most 20 cells)."""
        return joint_bars(snap.q, *snap.limits, width=max(min(self.columns - 17, 20), 5))


PANEL = JointsPanel
