"""The hand panel: the right hand seen from above, with the palm marker of eq. 7.8."""

from __future__ import annotations

from gesturefsm.ui.live import Snapshot
from gesturefsm.ui.panels import hand_view
from gesturefsm.ui.widgets.panel import Panel


class HandPanel(Panel):
    """Fingertips (t i m r p) and the palm (``O`` near the sensor, ``o``, ``.`` far) over the box."""

    ID = "hand"

    def draw(self, snap: Snapshot) -> str:
        """The top view, as large as the panel allows."""
        return "hand (top view)\n" + hand_view(
            snap.hand, width=max(min(self.columns - 2, 48), 12), height=max(self.rows - 2, 5)
        )


PANEL = HandPanel
