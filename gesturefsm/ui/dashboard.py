"""``gesturefsm dashboard``: what the live loop sees, recognises and does, in a terminal.

Panels: the hand (top view, palm marker sized by height, thesis eq. 7.8), the
gesture the recognizer selects (with ``unknown``), the machine's state path, the
tool pose and joints against their limits, IK status and manipulability, the
safety state, the event log, and the loop's rate. Keys: ``e`` e-stop (always),
``r`` reset it, ``m`` next mode (as holding point for 2 s), ``q`` quit, ``?`` help.
"""

from __future__ import annotations

import numpy as np
from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.containers import Grid
from textual.css.query import NoMatches
from textual.widgets import Footer, Header, Static

from gesturefsm.hand.features import FEATURE_INDEX
from gesturefsm.ui.live import LiveLoop

HELP = ("keys: e e-stop (always works) | r reset after an e-stop | m next mode | q quit | ? this help\n"
        "The arm follows the hand in interactive and live modes; grab near a box to hold it.")


def hand_view(values: dict, width: int = 34, height: int = 11) -> str:
    """Top view of the right hand over the interaction box (x right, z towards the user)."""
    grid = [[" "] * width for _ in range(height)]
    v = values.get("right")
    if v is None:
        return "\n".join("".join(r) for r in grid) + "\n  no hand"

    def put(x, z, ch):
        c = int((x + 0.15) / 0.30 * (width - 1))
        r = int((z + 0.12) / 0.24 * (height - 1))
        if 0 <= r < height and 0 <= c < width:
            grid[r][c] = ch

    for f in ("thumb", "index", "middle", "ring", "pinky"):
        put(v[FEATURE_INDEX[f"tip.{f}.x"]], v[FEATURE_INDEX[f"tip.{f}.z"]], f[0])
    y = v[FEATURE_INDEX["palm.y"]]
    marker = "O" if y < 0.15 else "o" if y < 0.25 else "."   # eq. 7.8: nearer the sensor, bigger
    put(v[FEATURE_INDEX["palm.x"]], v[FEATURE_INDEX["palm.z"]], marker)
    return "\n".join("".join(r) for r in grid) + f"\n  palm height {y * 100:4.1f} cm"


def joint_bars(q: np.ndarray, lo: np.ndarray, hi: np.ndarray, width: int = 20) -> str:
    rows = []
    for i, (a, l, h) in enumerate(zip(q, lo, hi)):
        pos = int((a - l) / (h - l) * (width - 1))
        bar = "".join("|" if k == pos else "-" for k in range(width))
        rows.append(f"j{i + 1} [{bar}] {np.degrees(a):7.1f} deg")
    return "\n".join(rows)


class Dashboard(App):
    CSS = """
    Grid { grid-size: 3 3; grid-gutter: 0 1; }
    Static { border: round $accent; padding: 0 1; }
    #log { column-span: 2; }
    """
    BINDINGS = [Binding("e", "estop", "E-STOP", priority=True), Binding("r", "reset", "reset"),
                Binding("m", "mode", "next mode"), Binding("question_mark", "help", "help"),
                Binding("q", "quit", "quit")]

    def __init__(self, loop: LiveLoop, source: str, refresh_hz: float = 25.0):
        super().__init__()
        self.loop = loop
        self.source = source
        self.refresh_hz = refresh_hz
        self.refreshes = 0

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False)
        with Grid():
            yield Static(id="hand")
            yield Static(id="gesture")
            yield Static(id="state")
            yield Static(id="robot")
            yield Static(id="joints")
            yield Static(id="safety")
            yield Static(id="log")
            yield Static(id="timing")
        yield Footer()

    def on_mount(self) -> None:
        self.title = "gesturefsm"
        self.sub_title = f"source: {self.source}"
        self.run_worker(self.loop.run, thread=True, exclusive=True, name="live-loop")
        self.set_interval(1.0 / self.refresh_hz, self.refresh_panels)

    def on_unmount(self) -> None:
        self.loop.stop()

    def refresh_panels(self) -> None:
        try:
            self._refresh()
        except NoMatches:  # the screen is going away (quit): nothing left to draw
            pass

    def _refresh(self) -> None:
        self.refreshes += 1
        if self.loop.error:
            self.query_one("#log", Static).update(f"the live loop stopped: {self.loop.error}")
            return
        s = self.loop.snapshot
        if s is None:
            return
        t = s.tick
        self.query_one("#hand", Static).update("hand (top view)\n" + hand_view(s.hand))
        tops = " ".join(f"{side}: {g}" for side, g in sorted(t.tops.items())) or "-"
        on = t.active.get("right", {})
        bars = "\n".join(f"{'#' if v else '.'} {name}" for name, v in on.items())
        self.query_one("#gesture", Static).update(f"gesture  {tops}\n{bars}")
        self.query_one("#state", Static).update("machine\n" + t.state.replace(",", "\n"))
        self.query_one("#robot", Static).update(
            f"tool  {np.round(t.tool, 3).tolist()} m\ntarget {np.round(t.target, 3).tolist()} m\n"
            f"IK {t.status}, manipulability {s.manipulability:.3f}, {s.ik_ms:.2f} ms")
        self.query_one("#joints", Static).update(joint_bars(s.q, *s.limits))
        st = "E-STOP" if t.safety.get("estop") else "holding (hand lost)" if t.safety.get("stale") else "engaged"
        self.query_one("#safety", Static).update(f"safety\n{st}")
        self.query_one("#log", Static).update("events\n" + "\n".join(s.events))
        stages = "\n".join(f"{k:12s}{v:6.2f} ms" for k, v in t.stage_ms.items())
        self.query_one("#timing", Static).update(
            f"loop {s.loop_hz:5.1f} Hz, tick {s.tick_ms:.2f} ms\n{stages}")

    def action_estop(self) -> None:
        self.loop.commands.put("estop")

    def action_reset(self) -> None:
        self.loop.commands.put("reset")

    def action_mode(self) -> None:
        self.loop.commands.put("right__point__hold__2s")

    def action_help(self) -> None:
        self.notify(HELP, timeout=8)


def demo(seconds: float = 1e9, realtime: bool = True) -> tuple[LiveLoop, str]:
    """The shipped demo: all three tasks' scene, the thesis behaviours, a simulated operator."""
    from pathlib import Path

    from gesturefsm.machine.behaviour import load_behaviour
    from gesturefsm.machine.engine import Engine
    from gesturefsm.robot.scene import load_scene
    from gesturefsm.scenario.operator import Operator

    root = Path(__file__).resolve().parents[2]
    scene = load_scene(root / "scenes" / "all_tasks.yaml")
    engine = Engine(load_behaviour(root / "behaviours" / "thesis.yaml", scene), scene)
    script = [{"reach": "box_a"}, {"pose": "grab", "seconds": 0.4}, {"reach": "goal:box_a"},
              {"pose": "open_hand", "seconds": 0.6}, {"reach": "button_1"}, {"gesture": "pin"},
              {"pose": "open_hand", "seconds": 1.0}, {"reach": "home"}]
    op = Operator(script, scene, "default", 0)
    return LiveLoop(engine, op.frames_until, op, realtime=realtime, seconds=seconds), "synthetic hand (demo operator)"
