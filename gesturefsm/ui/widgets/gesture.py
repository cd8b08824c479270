"""The gesture panel: what each hand shows, the latest dynamic gesture, and every gesture on or off."""

from __future__ import annotations

from gesturefsm.ui.live import Snapshot
from gesturefsm.ui.panels import gesture_bars
from gesturefsm.ui.widgets.panel import Panel


class GesturePanel(Panel):
    """The selected gesture per side; on/off (``#`` / ``.``) with probability bars for learned recognizers."""

    ID = "gesture"

    def draw(self, snap: Snapshot) -> str:
        """The gestures that fit the panel: what is on first, the rest counted."""
        t = snap.tick
        tops = "\n".join(f"  {side}: {g}" for side, g in sorted(snap.tops.items(), reverse=True)) or "  -"
        rows = max(self.rows - 2 - max(len(snap.tops), 1), 3)
        bars = gesture_bars(t.active.get("right", {}), snap.probabilities.get("right"), rows=rows, columns=self.columns)
        d = snap.last_dynamic
        dyn = "-" if d is None else f"{d[0]} (p {d[1]:.2f}) at {d[2]:.2f} s"
        return f"gesture\n{tops}\ndynamic  {dyn}\n{bars}"


PANEL = GesturePanel
