"""What every panel of the dashboard's main page is: a widget drawing the latest snapshot."""

from __future__ import annotations

from rich.text import Text
from textual.reactive import reactive
from textual.widgets import Static

from gesturefsm.ui.live import Snapshot


class Panel(Static):
    """A bordered panel that draws the loop's latest :class:`Snapshot`.

    ``snapshot`` is bound to the app's (``data_bind``): a new tick sets it and
    :meth:`draw` makes the panel's text from it. Lines wider than the panel end in ``…``
    instead of wrapping mid-phrase. A subclass sets ``ID`` (the panel's CSS id) and
    :meth:`draw`; ``BINDS`` names the app's reactives it is bound to."""

    ID = ""
    BINDS: tuple[str, ...] = ("snapshot",)
    DEFAULT_CLASSES = "panel"
    snapshot: reactive[Snapshot | None] = reactive(None, init=False)

    def __init__(self, stable: bool = False):
        """``stable``: draw no wall-clock figures (rates, latencies), for snapshot tests."""
        super().__init__(markup=False, id=self.ID)
        self.stable = stable

    def watch_snapshot(self) -> None:
        """A new tick: draw it."""
        self.redraw()

    def on_resize(self) -> None:
        """A new size: draw the last tick again, fitted to it."""
        self.redraw()

    def redraw(self) -> None:
        """Draw the latest snapshot (nothing before the first)."""
        if self.snapshot is not None:
            self.show(self.draw(self.snapshot))

    def show(self, content: str | Text) -> None:
        """Show ``content``, each line cut to the panel's width with ``…``."""
        width = self.content_region.width
        text = content if isinstance(content, Text) else Text(content)
        if width > 0:
            lines = text.split("\n", allow_blank=True)
            for line in lines:
                line.truncate(width, overflow="ellipsis")
            text = Text("\n").join(lines)
        self.update(text)

    @property
    def rows(self) -> int:
        """The text rows inside the border."""
        return self.content_region.height

    @property
    def columns(self) -> int:
        """The text columns inside the border and padding."""
        return self.content_region.width

    def draw(self, snap: Snapshot) -> str | Text:
        """The panel's text for ``snap``."""
        raise NotImplementedError
