"""The robot view panel: the scene as the robot's renderer draws it, in half-block cells."""

from __future__ import annotations

from rich.text import Text

from gesturefsm.ui.widgets.panel import Panel


class ViewPanel(Panel):
    """The latest picture of the scene (a few a second); where the backend has no renderer, why not.

    The picture comes from the app's :class:`~gesturefsm.ui.robotview.RobotView` (``app.view``),
    which the app starts before the loop; the panel polls it, since pictures keep coming
    after the loop's last tick."""

    ID = "view"
    BINDS: tuple[str, ...] = ()  # not the ticks: pictures come at their own pace
    POLL_S = 0.1

    def on_mount(self) -> None:
        """Say what the panel will show, and look for pictures."""
        view = getattr(self.app, "view", None)
        if view is None:
            off = not getattr(self.app, "robot_view", True)
            self.update("robot view\n" + ("off" if off else "none: this robot backend has no renderer"))
        else:
            self.redraw()
            self.set_interval(self.POLL_S, self._poll)

    def _poll(self) -> None:
        view = self.app.view
        view.resize(self.columns, self.rows - 1)
        if view.poll():
            self.redraw()

    def redraw(self) -> None:
        """The head line (the picture's time, what it cost) and the picture (at a new size too)."""
        view = self.app.view
        if view is None:  # what on_mount said stays
            return
        head = "robot view" if view.image_t is None else f"robot view  t {view.image_t:.2f} s"
        if not self.stable and view.render_ms is not None:
            head += f", drawn in {view.render_ms:.0f} ms"
        self.update(Text(head + "\n").append_text(view.text()))


PANEL = ViewPanel
