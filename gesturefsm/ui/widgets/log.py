"""The events panel: the newest events that fit, or why the live loop stopped."""

from __future__ import annotations

from textual.reactive import reactive

from gesturefsm.ui.live import Snapshot
from gesturefsm.ui.panels import latest_lines
from gesturefsm.ui.widgets.panel import Panel


class LogPanel(Panel):
    """Gesture events, robot notes and keys, newest last, one line each."""

    ID = "log"
    BINDS = ("snapshot", "error")
    error: reactive[str | None] = reactive(None, init=False)

    def watch_error(self) -> None:
        """The loop stopped on an error: say so instead of the events."""
        self.redraw()

    def redraw(self) -> None:
        """The loop's error, else the latest events."""
        if self.error:
            self.show(f"the live loop stopped: {self.error}")
        else:
            super().redraw()

    def draw(self, snap: Snapshot) -> str:
        """The newest events, one row each (a long one ends in ``…``)."""
        return "events\n" + "\n".join(latest_lines(snap.events, 10**6, self.rows - 1))


PANEL = LogPanel
