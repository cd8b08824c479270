"""The safety panel: engaged, holding (the hand is lost) or E-STOP, recording, a source's trouble."""

from __future__ import annotations

from rich.text import Text

from gesturefsm.ui.live import Snapshot
from gesturefsm.ui.widgets.panel import Panel


class SafetyPanel(Panel):
    """E-STOP in white on red until ``r``; a recording under way; a camera that stopped."""

    ID = "safety"

    def draw(self, snap: Snapshot) -> Text:
        """The safety state, then what is being recorded, then the source's problem."""
        t = snap.tick
        out = Text("safety\n")
        if t.safety.get("estop"):
            out.append(" E-STOP ", style="bold white on red")
            out.append("  r resets")
        else:
            out.append("holding (hand lost)" if t.safety.get("stale") else "engaged")
        if snap.recording:
            out.append(f"\nrecording {snap.recording}")
        if snap.source_problem:
            out.append(f"\nsource: {snap.source_problem}", style="bold")
        return out


PANEL = SafetyPanel
