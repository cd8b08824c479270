"""The timing panel: the loop's rate and each stage's time per tick."""

from __future__ import annotations

from gesturefsm.ui.live import Snapshot
from gesturefsm.ui.widgets.panel import Panel


class TimingPanel(Panel):
    """Loop rate (Hz) and tick time; hand, recognition, machine and motion (IK + robot) in ms."""

    ID = "timing"

    def draw(self, snap: Snapshot) -> str:
        """The figures, or dashes in a stable view (snapshot tests)."""
        stages = snap.tick.stage_ms
        if self.stable:
            return "loop -- Hz (stable view)\n" + "\n".join(f"{k:12s}  -- ms" for k in stages)
        return f"loop {snap.loop_hz:5.1f} Hz, tick {snap.tick_ms:.2f} ms\n" + "\n".join(
            f"{k:12s}{v:6.2f} ms" for k, v in stages.items()
        )


PANEL = TimingPanel
