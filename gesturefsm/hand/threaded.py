"""A live source read in its own thread, drained by a loop that steps on its own clock."""

from __future__ import annotations


class LiveFrames:
    """A live source (a Leap, a camera) read in its own thread; ``frames(t)`` drains what has arrived."""

    def __init__(self, source):
        import queue
        import threading

        self._q: queue.Queue = queue.Queue()
        self.error: str | None = None
        self.source = source

        def pump():
            try:
                for f in source:
                    self._q.put(f)
            except Exception as e:  # a device that goes away: said in the app
                self.error = f"{type(e).__name__}: {e}"

        threading.Thread(target=pump, daemon=True, name="live-source").start()

    @property
    def problem(self) -> str | None:
        """What is wrong with the source now (a camera that stopped delivering), else None."""
        return self.error or getattr(self.source, "problem", None)

    def __call__(self, t: float) -> list:
        out = []
        while not self._q.empty():
            out.append(self._q.get_nowait())
        return out
