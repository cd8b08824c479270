"""The playback bar: the behaviour's path, where it was asked to be and where the tool is."""

from __future__ import annotations

from gesturefsm.ui.live import Snapshot
from gesturefsm.ui.panels import playback_bar
from gesturefsm.ui.widgets.panel import Panel


class PlaybackPanel(Panel):
    """``R`` the position asked for, ``T`` the tool's, along the path (m)."""

    ID = "playback"
    DEFAULT_CLASSES = "bar"

    def draw(self, snap: Snapshot) -> str:
        """One line: the path, playing / scrubbing / stopped, the bar and the two positions."""
        pb = snap.playback
        if pb is None:
            return "playback: the behaviour has no path"
        what = "playing" if pb.playing else "scrubbing" if pb.scrubbing else "stopped"
        return (
            f"path {pb.path} {what} {playback_bar(pb.requested, pb.reached, pb.length)} "
            f"R {pb.requested:.2f} / T {pb.reached:.2f} of {pb.length:.2f} m"
        )


PANEL = PlaybackPanel
