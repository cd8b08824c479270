"""A live setting as a slider without a mouse: left / right change it a step."""

from __future__ import annotations

from textual.binding import Binding
from textual.widgets import Static

from gesturefsm.machine.settings import Setting


class SettingSlider(Static, can_focus=True):
    """One live setting: left/right change it by a step, up/down move between settings."""

    BINDINGS = [
        Binding("left", "nudge(-1)", "less", show=False, tooltip="the focused setting a step down, applied live"),
        Binding("right", "nudge(1)", "more", show=False, tooltip="the focused setting a step up, applied live"),
        Binding("up", "app.focus_previous", "previous", show=False, tooltip="the previous setting"),
        Binding("down", "app.focus_next", "next", show=False, tooltip="the next setting"),
    ]

    def __init__(self, setting: Setting, apply, **kw):
        """``apply(key, value)`` hands a changed value to the live loop."""
        super().__init__(markup=False, **kw)
        self.setting = setting
        self._apply = apply

    def on_mount(self) -> None:
        """Show the setting."""
        self.update(self.text())

    def text(self, width: int = 24) -> str:
        """The setting as one line: its label and a ``width``-wide bar with its value, or ``< value >``."""
        s = self.setting
        if s.kind == "float":
            k = int(round((float(s.value) - s.lo) / (s.hi - s.lo) * (width - 1)))
            bar = "".join("|" if i == k else "-" for i in range(width))
            return f"{s.label:28s} [{bar}] {float(s.value):.3f}"
        return f"{s.label:28s} < {s.value} >"

    def action_nudge(self, direction: int) -> None:
        """Left / right: change the setting a step in ``direction`` and apply it."""
        s = self.setting
        s.value = s.nudged(direction)
        self._apply(s.key, s.value)
        self.update(self.text())
