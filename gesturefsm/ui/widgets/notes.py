"""A page's notes: the live loop's latest messages (what a command did)."""

from __future__ import annotations

from textual.reactive import reactive
from textual.widgets import Static


class Notes(Static):
    """The newest ``count`` of the loop's messages, bound to the app's ``messages``."""

    messages: reactive[tuple[str, ...]] = reactive((), init=False)

    def __init__(self, count: int, id: str):
        super().__init__("", id=id, classes="note", markup=False)
        self.count = count

    def watch_messages(self, messages: tuple[str, ...]) -> None:
        """New messages: show the newest."""
        self.update("\n".join(messages[-self.count :]))
