"""Progress of long work (training, studies, tuning, reading many files), always on stderr:
stdout is kept for results (with ``--json``, for the one JSON object).

On a terminal it is a rich bar, redrawn in place; piped (a log, CI, ``2> file``) it is one
plain line each tenth of the way, which a log keeps and a person tailing it can read.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO, TypeVar
from collections.abc import Iterable, Iterator

T = TypeVar("T")


class Progress:
    """``with Progress("study", 20, "operators") as p: ... p.advance()``: a bar or lines on stderr."""

    def __init__(
        self,
        what: str,
        total: int,
        unit: str = "",
        stream: TextIO | None = None,
        tty: bool | None = None,
        steps: int = 10,
    ):
        """``tty``: draw a bar (default: when ``stream``, stderr by default, is a terminal);
        ``steps``: how many lines a piped run prints over the whole job."""
        self.what, self.total, self.unit = what, max(int(total), 0), unit
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.steps = max(int(steps), 1)
        self.done = 0
        self._said = 0  # the last tenth (step) a piped line was printed for
        self._bar = self._task = None
        self._t0 = time.monotonic()

    def __enter__(self) -> "Progress":
        self._t0 = time.monotonic()
        if self.tty:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress as Bar,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._bar = Bar(
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn(self.unit),
                TimeElapsedColumn(),
                TimeRemainingColumn(),
                TextColumn("{task.fields[note]}"),
                console=Console(file=self.stream, force_terminal=True),
            )
            self._bar.start()
            self._task = self._bar.add_task(self.what, total=self.total or None, note="")
        return self

    def update(self, done: int, note: str = "") -> None:
        """``done`` of ``total`` are finished; ``note`` is shown beside (e.g. the loss)."""
        self.done = min(int(done), self.total) if self.total else int(done)
        if self._bar is not None:
            self._bar.update(self._task, completed=self.done, note=note)
            return
        step = self.done * self.steps // self.total if self.total else 0
        if step > self._said or (self.done == self.total and self._said < self.steps):
            self._said = self.steps if self.done == self.total else step
            print(self.line(note), file=self.stream, flush=True)

    def advance(self, n: int = 1, note: str = "") -> None:
        """``n`` more are finished."""
        self.update(self.done + n, note)

    def line(self, note: str = "") -> str:
        """The piped form: ``study: 4/20 operators (20%), 12 s``."""
        pct = f" ({100 * self.done // self.total}%)" if self.total else ""
        unit = f" {self.unit}" if self.unit else ""
        extra = f", {note}" if note else ""
        return f"{self.what}: {self.done}/{self.total}{unit}{pct}, {time.monotonic() - self._t0:.0f} s{extra}"

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.stop()


def track(items: Iterable[T], what: str, total: int | None = None, unit: str = "", **kw) -> Iterator[T]:
    """Each item of ``items`` in turn, with progress as they are taken (``total``: ``len(items)``)."""
    items = list(items) if total is None and not hasattr(items, "__len__") else items
    with Progress(what, len(items) if total is None else total, unit, **kw) as p:
        for item in items:
            yield item
            p.advance()


def reporter(what: str, unit: str = "", **kw):
    """A callback ``show(done, total, note="")`` for library code that counts its own work
    (a training loop's epochs, a study's runs): a new bar (or run of lines) for each job,
    closed when ``done`` reaches ``total``."""
    state: dict = {}

    def show(done: int, total: int, note: str = "") -> None:
        p = state.get("p")
        if p is None or p.total != total or done < p.done:  # a new job (calibration, then the final fit)
            if p is not None:
                p.__exit__(None, None, None)
            p = state["p"] = Progress(what, total, unit, **kw).__enter__()
        p.update(done, note)
        if done >= total:
            p.__exit__(None, None, None)
            state.pop("p")

    return show


def epochs(what: str = "training", **kw):
    """A training loop's callback ``show(epoch, total, loss)``."""
    show = reporter(what, "epochs", **kw)
    return lambda ep, total, loss: show(ep, total, f"loss {loss:.4f}")
