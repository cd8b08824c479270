"""The dashboard's robot view: a backend's renderer drawn in the terminal with half blocks.

The renderer (what ``Engine.renderer()`` gives, where the robot's backend has one) draws in a
process of its own: the loop only copies the scene's state a few times per simulated second
and hands it over without waiting. The dashboard takes the pictures as they come and draws
each as ``▀`` cells, the upper pixel in the foreground colour, the lower in the background.
Nothing here moves the arm.
"""

from __future__ import annotations

import threading

import numpy as np


def half_blocks(image: np.ndarray):
    """An RGB image ``(2R, C, 3)`` as rich Text of R lines of C ``▀`` cells."""
    from rich.color import Color
    from rich.style import Style
    from rich.text import Text

    out = Text(no_wrap=True, overflow="crop")
    rgb = [[tuple(px) for px in row] for row in image.tolist()]  # Python ints: rich takes them fast
    styles: dict = {}  # most cells repeat a colour pair (the background, the table)
    for r in range(0, len(rgb) - 1, 2):
        top, bottom = rgb[r], rgb[r + 1]
        run, style = 0, None
        for c in range(len(top)):
            s = styles.get((top[c], bottom[c]))
            if s is None:
                s = styles[top[c], bottom[c]] = Style(color=Color.from_rgb(*top[c]), bgcolor=Color.from_rgb(*bottom[c]))
            if s != style and run:
                out.append("▀" * run, style)
                run = 0
            style, run = s, run + 1
        if run:
            out.append("▀" * run, style)
        if r + 3 < len(rgb):
            out.append("\n")
    return out


class RobotView:
    """The scene's picture for the dashboard. :meth:`observe` is an engine observer (the loop's
    thread): it copies the state every ``1 / hz`` simulated seconds and sends it to the renderer
    when the renderer is free, else keeps it as the next to send. :meth:`poll` (the dashboard's
    thread) says whether pictures came back."""

    def __init__(self, renderer, hz: float = 4.0, size: tuple[int, int] = (40, 12)):
        """``renderer``: a backend's renderer (``state(t)``, ``start()``, ``request(state, size)``)."""
        self.renderer, self.period = renderer, 1.0 / hz
        self.size = size
        self.image: np.ndarray | None = None
        self.image_t: float | None = None
        self.render_ms: float | None = None
        self.frames = 0
        self._next = 0.0
        self._lock = threading.Lock()
        self._latest = None  # a state copied, not yet sent
        self._sent = None  # the last one sent
        self._busy = False
        self._shown = 0
        self._conn = self._proc = None

    def start(self) -> "RobotView":
        """Start the renderer process and the thread that reads its pictures."""
        self._proc = self.renderer.start()
        self._conn = self._proc.stdin
        threading.Thread(target=self._read, args=(self._proc.stdout,), daemon=True, name="robot-view").start()
        return self

    def _read(self, pipe) -> None:
        """The pictures as they come (a blocking read: no GIL held while waiting)."""
        from gesturefsm.robot.mirror import read_picture

        while True:
            picture = read_picture(pipe)
            if picture is None:
                self._conn = None
                return
            with self._lock:
                self.image_t, self.image, self.render_ms = picture.t, picture.image, picture.render_ms
                self.frames += 1
                self._busy = False
                self._send()

    def observe(self, tick) -> None:
        """Engine observer: a copy of the scene's state, a few times per simulated second."""
        if tick.t + 1e-9 < self._next:
            return
        self._next = tick.t + self.period
        self._offer(self.renderer.state(tick.t))

    def _offer(self, state) -> None:
        with self._lock:
            self._latest = state
            if not self._busy:
                self._send()

    def _send(self) -> None:  # with the lock held
        state, self._latest = self._latest, None
        if state is None or self._conn is None:
            return
        try:
            self._conn.write(self.renderer.request(state, self.size))
            self._conn.flush()
        except (OSError, ValueError):  # the renderer is gone: the panel says so
            self._conn = None
            return
        self._sent, self._busy = state, True

    def resize(self, cols: int, rows: int) -> None:
        """The panel's size in cells; a new size draws the last state again at that size."""
        cols, rows = max(int(cols), 4), max(int(rows), 2)
        if (cols, rows) == self.size:
            return
        with self._lock:
            self.size = (cols, rows)
            if self._latest is None and self._sent is not None:
                self._latest = self._sent
            if not self._busy:
                self._send()

    def poll(self) -> bool:
        """True when a picture came since the last call (the dashboard then redraws the panel)."""
        with self._lock:
            got, self._shown = self.frames != self._shown, self.frames
        return got

    @property
    def alive(self) -> bool:
        """The renderer process runs and its pipe is open."""
        return self._proc is not None and self._proc.poll() is None and self._conn is not None

    def caught_up(self) -> bool:
        """The picture shown is of the last state copied, at the panel's size (for tests)."""
        with self._lock:
            return (
                not self._busy
                and self._latest is None
                and self.image is not None
                and self.image.shape[1] == self.size[0]
                and self.image.shape[0] == 2 * self.size[1]
            )

    def text(self):
        """The picture as half-block Text (or a line saying why there is none yet)."""
        from rich.text import Text

        if self.image is None:
            return Text("drawing the scene..." if self.alive or self._proc is None else "the renderer stopped")
        cols, rows = self.size  # a picture drawn for a larger panel (it was resized meanwhile) is cut to fit
        return half_blocks(self.image[: 2 * rows, :cols])

    def close(self) -> None:
        """Stop the renderer."""
        with self._lock:
            conn, self._conn = self._conn, None
        if conn is not None:
            try:
                conn.close()  # end of input: the renderer returns
            except OSError:
                pass
        if self._proc is not None:
            try:
                self._proc.wait(timeout=5)
            except Exception:
                self._proc.kill()
                self._proc.wait()
