"""The machine panel: the state path, and a scenario's criteria with its result."""

from __future__ import annotations

from rich.text import Text

from gesturefsm.ui.live import Snapshot
from gesturefsm.ui.widgets.panel import Panel


class StatePanel(Panel):
    """The machine's nested state, one level a line; a scenario's criteria ticked off as they hold."""

    ID = "state"

    def draw(self, snap: Snapshot) -> Text:
        """The state, then the criteria (green once they hold) and PASS / FAIL at the end."""
        out = Text("machine\n" + snap.tick.state.replace(",", "\n"))
        if snap.criteria:
            style = ("bold green" if snap.result == "PASS" else "bold red") if snap.result else ""
            out.append("\ncriteria" + (f" {snap.result}" if snap.result else ""), style=style)
            for o in snap.criteria:
                out.append(f"\n {'ok' if o.ok else '--'} {o.criterion}", style="green" if o.ok else "")
        return out


PANEL = StatePanel
