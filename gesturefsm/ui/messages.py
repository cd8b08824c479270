"""What the live loop tells the dashboard: one message carrying the latest tick."""

from __future__ import annotations

from textual.message import Message

from gesturefsm.ui.live import Snapshot


class Ticked(Message):
    """The loop moved on: its latest :class:`~gesturefsm.ui.live.Snapshot` (None before the
    first tick), its latest messages, and why it stopped if it stopped on an error. Posted
    from the loop's thread (``post_message`` is thread-safe) a few dozen times a second."""

    def __init__(self, snapshot: Snapshot | None, messages: tuple[str, ...], error: str | None):
        super().__init__()
        self.snapshot = snapshot
        self.messages = messages
        self.error = error
