"""The problem panel: why nothing runs (a bad file, a missing device), in place of the main page."""

from __future__ import annotations

from textual.widgets import Static


class ProblemPanel(Static):
    """The source, the reason it could not start, and what to do: shown, not an empty box."""

    def __init__(self, source: str, problem: str):
        super().__init__(
            f"source: {source}\n\n{problem}\n\nNothing is running; q quits (exit code 2).",
            id="problem",
            markup=False,
        )
