"""``gesturefsm dashboard``: what the live loop sees, recognises and does, in a terminal.

Pages (thesis 5.4): **main** (the hand, top view with the palm marker of eq. 7.8;
gestures on/off with probability bars for learned recognizers; the machine's state
path; tool, target, IK status and manipulability; joints against limits; safety;
events; per-stage latency and loop rate; the playback bar), **configure** (live
thresholds, abstention, mapping; saved as YAML), **record** (recordings into a
dataset folder; the live thresholds calibrated to one user's recordings), **evaluate** (a confusion matrix of the live gesture file on a
dataset). The loop runs in its own thread at the sensor rate; the pages read
its snapshots at ``refresh_hz`` and post commands, so the UI never slows the loop.
"""

from __future__ import annotations

from pathlib import Path

from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.containers import Grid, Horizontal, Vertical, VerticalScroll
from textual.css.query import NoMatches
from textual.screen import ModalScreen
from rich.text import Text
from textual.widgets import Button, Footer, Header, Input, Label, Static, TabbedContent, TabPane

from gesturefsm import shipped
from gesturefsm.hand.threaded import LiveFrames  # noqa: F401  (build() and tests use it from here)
from gesturefsm.ui.live import LiveLoop
from gesturefsm.machine.settings import Setting, read_settings
from gesturefsm.ui.panels import gesture_bars, hand_view, joint_bars, latest_lines, playback_bar

# Keys that stand in for gestures: the behaviour decides what they do, as for the hand.
KEY_GESTURES = {
    "m": ("point.hold:2", "next mode (as holding point for 2 s)"),
    "p": ("pinch.onset", "pinch: play / stop the path in playback"),
    "w": ("swipe_left", "swipe left: rewind in playback, a step in iterative"),
}

HELP = """keys
  e, ctrl+e   E-STOP: always (e types an e in a text field; ctrl+e stops there too)
  r           reset after an e-stop
  m / p / w   gestures by key: next mode / pinch (play, stop) / swipe left (rewind)
  [ / ]       scrub the path back / forward (playback mode, stopped)
  1 2 3 4     pages: main, configure, record, evaluate (F1-F4 too, also inside a text field)
  up/down     on the configure page: the previous / next setting
  left/right  on the configure page: change the focused setting
  tab         into the next field; escape leaves a text field (then 1-4, q, m ... are keys again)
  ctrl+s      save the settings as YAML (configure page)
  ?           this help (escape closes it)
  q           quit

The arm follows the hand in live and interactive modes; grab near a box to hold it.
Nothing typed or clicked here moves the robot except through the behaviour."""


class HelpScreen(ModalScreen):
    """The key help, over the dashboard until closed."""

    BINDINGS = [Binding("escape,question_mark,q", "app.pop_screen", "close")]

    def compose(self) -> ComposeResult:
        """The help text."""
        yield Static(HELP, id="help", markup=False)


class SettingSlider(Static, can_focus=True):
    """One live setting: left/right change it by a step (a slider without a mouse)."""

    BINDINGS = [
        Binding("left", "nudge(-1)", "less", show=False),
        Binding("right", "nudge(1)", "more", show=False),
        Binding("up", "app.focus_previous", "previous", show=False),
        Binding("down", "app.focus_next", "next", show=False),
    ]

    def __init__(self, setting: Setting, apply, **kw):
        super().__init__(markup=False, **kw)
        self.setting = setting
        self._apply = apply

    def on_mount(self) -> None:
        """Show the setting."""
        self.update(self.text())

    def text(self, width: int = 24) -> str:
        """The setting as one line: its label and a ``width``-wide bar with its value, or ``< value >``."""
        s = self.setting
        if s.kind == "float":
            k = int(round((float(s.value) - s.lo) / (s.hi - s.lo) * (width - 1)))
            bar = "".join("|" if i == k else "-" for i in range(width))
            return f"{s.label:28s} [{bar}] {float(s.value):.3f}"
        return f"{s.label:28s} < {s.value} >"

    def action_nudge(self, direction: int) -> None:
        """Left / right: change the setting a step in ``direction`` and apply it."""
        s = self.setting
        s.value = s.nudged(direction)
        self._apply(s.key, s.value)
        self.update(self.text())


class Dashboard(App):
    """The dashboard app: the main page of panels, the configure page, recording and evaluation."""

    CSS = """
    Grid { grid-size: 3 3; grid-gutter: 0 1; grid-rows: 3fr 2fr 2fr; }
    .panel { border: round $accent; padding: 0 1; height: 100%; }
    #playback { height: 3; border: round $accent; padding: 0 1; }
    #help { border: thick $accent; background: $panel; padding: 1 2; width: 100; height: auto; }
    HelpScreen { align: center middle; }
    SettingSlider { height: 1; }
    SettingSlider:focus { background: $accent 30%; }
    Input { width: 60; }
    .row { height: auto; }
    .note { height: auto; padding: 0 1; }
    """
    BINDINGS = [
        Binding("e", "estop_key", "E-STOP", priority=True),
        Binding("ctrl+e", "estop", "E-STOP", priority=True, show=False),
        Binding("r", "reset", "reset"),
        Binding("m", "gesture('m')", "mode"),
        Binding("p", "gesture('p')", "play/stop", show=False),
        Binding("w", "gesture('w')", "rewind", show=False),
        Binding("left_square_bracket", "scrub('back')", "scrub -", show=False),
        Binding("right_square_bracket", "scrub('forward')", "scrub +", show=False),
        *[
            Binding(k, f"page_key('{k}', '{name}')", name, priority=True)
            for k, name in (("1", "main"), ("2", "configure"), ("3", "record"), ("4", "evaluate"))
        ],
        *[
            Binding(f"f{i}", f"page('{name}')", name, priority=True, show=False)
            for i, name in enumerate(("main", "configure", "record", "evaluate"), 1)
        ],
        Binding("escape", "leave_field", "leave the field", show=False),
        Binding("ctrl+s", "save", "save settings", show=False),
        Binding("question_mark", "help", "help"),
        Binding("q", "quit", "quit"),
    ]

    def __init__(
        self,
        loop: LiveLoop | None,
        source: str,
        refresh_hz: float = 25.0,
        stable: bool = False,
        problem: str | None = None,
        record_dir: str = "recordings",
        settings_dir: str = "settings",
        robot_view: bool = True,
    ):
        """``stable``: show no wall-clock figures (rates, latencies), for snapshot tests.
        ``problem``: the source could not start; the app says why instead of running a loop.
        ``robot_view``: draw the scene (in a process of its own; bench/robot_view.py compares)."""
        super().__init__()
        self.loop = loop
        self.source = source
        self.refresh_hz = refresh_hz
        self.stable = stable
        self.problem = problem
        self.refreshes = 0
        self.record_dir = record_dir
        self.settings_dir = settings_dir
        self.settings = read_settings(loop.engine) if loop is not None else []
        self.last_report: str | None = None
        self.view = None  # the robot view's renderer (ui/robotview.py), for a simulated scene
        self.robot_view = robot_view

    # -- layout ---------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        """The pages: main (the panels, or the problem), configure, record and evaluate."""
        yield Header(show_clock=False)
        with TabbedContent(initial="main"):
            with TabPane("main", id="main"):
                if self.problem:
                    yield Static(
                        f"source: {self.source}\n\n{self.problem}\n\nNothing is running; q quits.",
                        id="problem",
                        classes="panel",
                        markup=False,
                    )
                else:
                    with Grid():
                        for pid in ("hand", "gesture", "view", "robot", "joints", "safety", "log", "state", "timing"):
                            yield Static(id=pid, classes="panel", markup=False)
                    yield Static(id="playback", markup=False)
            with TabPane("configure", id="configure"):
                with VerticalScroll():
                    for i, s in enumerate(self.settings):
                        yield SettingSlider(s, self._set, id=f"setting-{i}")
                    with Horizontal(classes="row"):
                        yield Input(
                            self.settings_dir, placeholder="folder for gestures.yaml + mapping.yaml", id="settings-dir"
                        )
                        yield Button("save (ctrl+s)", id="save")
                    yield Static("", id="config-note", classes="note", markup=False)
            with TabPane("record", id="record"):
                with Vertical():
                    yield Label("dataset folder (DIR/<user>/<label>-<rep>.npz)")
                    yield Input(self.record_dir, placeholder="dataset folder", id="rec-dir")
                    yield Label("user")
                    yield Input("me", placeholder="user", id="rec-user")
                    yield Label("label (tab into a field to type; escape leaves it)")
                    yield Input("", placeholder="label, e.g. wave or swipe#palm", id="rec-label")
                    yield Label("seconds")
                    yield Input("2.0", placeholder="seconds", id="rec-seconds")
                    yield Button("record", id="record-button")
                    yield Static("", id="rec-note", classes="note", markup=False)
                    yield Button("calibrate the gestures to this user's recordings", id="calibrate-button")
                    yield Static("", id="cal-note", classes="note", markup=False)
            with TabPane("evaluate", id="evaluate"):
                with Vertical():
                    yield Label("dataset folder")
                    yield Input("", placeholder="dataset folder DIR/<user>/<label>-<rep>.<ext>", id="eval-dir")
                    yield Label("label map (optional)")
                    yield Input("", placeholder="label map YAML (optional)", id="eval-labels")
                    yield Button("evaluate the live gesture file", id="eval-button")
                    yield Static("", id="eval-report", classes="note", markup=False)
        yield Footer()

    def on_mount(self) -> None:
        """Start the live loop in a worker thread and the panel refresh timer."""
        if self.stable:  # a blinking cursor would make every snapshot differ
            for field in self.query(Input):
                field.cursor_blink = False
        self.title = "gesturefsm"
        self.sub_title = f"source: {self.source}"
        if self.loop is not None:
            self._start_view()
            self.run_worker(self.loop.run, thread=True, exclusive=True, name="live-loop", group="loop")
            self.set_interval(1.0 / self.refresh_hz, self.refresh_panels)

    def on_unmount(self) -> None:
        """Stop the live loop."""
        if self.loop is not None:
            self.loop.stop()
        if self.view is not None:
            self.view.close()

    def _start_view(self) -> None:
        """The robot view draws in a process of its own, from copies of the scene's state the
        loop makes a few times per simulated second (an observer registered before the loop starts)."""
        from gesturefsm.ui.robotview import RobotView

        engine = self.loop.engine
        if self.robot_view and hasattr(engine.sim, "cid") and getattr(engine.scene, "path", None):
            self.view = RobotView(engine.sim, engine.scene).start()
            engine.observers.append(self.view.observe)

    # -- the main page ----------------------------------------------------------------------
    def refresh_panels(self) -> None:
        """Redraw the panels from the loop's latest snapshot."""
        try:
            self._refresh()
        except NoMatches:  # the screen is going away (quit): nothing left to draw
            pass

    def _refresh(self) -> None:
        self.refreshes += 1
        loop = self.loop
        notes = list(loop.messages)[-6:]
        self.query_one("#rec-note", Static).update("\n".join(notes))
        self.query_one("#config-note", Static).update("\n".join(notes[-3:]))
        if loop.error:
            self.query_one("#log", Static).update(f"the live loop stopped: {loop.error}")
            return
        s = loop.snapshot
        if s is None:
            return
        t = s.tick
        hand_rows = max(self.query_one("#hand", Static).content_region.height - 2, 5)
        self.query_one("#hand", Static).update("hand (top view)\n" + hand_view(s.hand, height=hand_rows))
        tops = "\n".join(f"  {side}: {g}" for side, g in sorted(s.tops.items(), reverse=True)) or "  -"
        rows = max(self.query_one("#gesture", Static).content_region.height - 2 - max(len(s.tops), 1), 3)
        bars = gesture_bars(
            t.active.get("right", {}),
            s.probabilities.get("right"),
            rows=rows,
            columns=self.query_one("#gesture", Static).content_region.width,
        )
        dyn = (
            "-"
            if s.last_dynamic is None
            else f"{s.last_dynamic[0]} (p {s.last_dynamic[1]:.2f}) at {s.last_dynamic[2]:.2f} s"
        )
        self.query_one("#gesture", Static).update(f"gesture\n{tops}\ndynamic  {dyn}\n{bars}")
        machine = Text("machine\n" + t.state.replace(",", "\n"))
        if s.criteria:  # a scenario: its criteria, live, and the result at the end
            machine.append(
                "\ncriteria" + (f" {s.result}" if s.result else ""),
                style=("bold green" if s.result == "PASS" else "bold red") if s.result else "",
            )
            for o in s.criteria:
                machine.append(f"\n {'ok' if o.ok else '--'} {o.criterion}", style="green" if o.ok else "")
        self.query_one("#state", Static).update(machine)
        ik_ms = "" if self.stable else f", {s.ik_ms:.2f} ms"
        xyz = lambda v: " ".join(f"{c:+.3f}" for c in v)  # noqa: E731
        self.query_one("#robot", Static).update(
            f"tool   {xyz(t.tool)} m\ntarget {xyz(t.target)} m\nIK {t.status}, manip. {s.manipulability:.3f}{ik_ms}"
        )
        jw = max(min(self.query_one("#joints", Static).content_region.width - 17, 20), 5)
        self.query_one("#joints", Static).update(joint_bars(s.q, *s.limits, width=jw))
        safety = Text("safety\n")
        if t.safety.get("estop"):
            safety.append(" E-STOP ", style="bold white on red")
            safety.append("  r resets")
        else:
            safety.append("holding (hand lost)" if t.safety.get("stale") else "engaged")
        if s.recording:
            safety.append(f"\nrecording {s.recording}")
        problem = getattr(loop.frames_until, "problem", None)  # a camera that stopped, said here
        if problem:
            safety.append(f"\nsource: {problem}", style="bold")
        self.query_one("#safety", Static).update(safety)
        self._refresh_view()
        log = self.query_one("#log", Static).content_region
        self.query_one("#log", Static).update("events\n" + "\n".join(latest_lines(s.events, log.width, log.height - 1)))
        if self.stable:
            timing = "loop -- Hz (stable view)\n" + "\n".join(f"{k:12s}  -- ms" for k in t.stage_ms)
        else:
            timing = f"loop {s.loop_hz:5.1f} Hz, tick {s.tick_ms:.2f} ms\n" + "\n".join(
                f"{k:12s}{v:6.2f} ms" for k, v in t.stage_ms.items()
            )
        self.query_one("#timing", Static).update(timing)
        pb = s.playback
        if pb is None:
            self.query_one("#playback", Static).update("playback: the behaviour has no path")
        else:
            what = "playing" if pb.playing else "scrubbing" if pb.scrubbing else "stopped"
            self.query_one("#playback", Static).update(
                f"path {pb.path} {what} {playback_bar(pb.requested, pb.reached, pb.length)} "
                f"R {pb.requested:.2f} / T {pb.reached:.2f} of {pb.length:.2f} m"
            )

    def _refresh_view(self) -> None:
        panel = self.query_one("#view", Static)
        if self.view is None:
            if self.refreshes <= 1:
                panel.update(
                    "robot view\n"
                    + ("off" if not self.robot_view else "none: this robot backend has no simulated scene")
                )
            return
        box = panel.content_region
        self.view.resize(box.width, box.height - 1)
        if self.view.poll() or self.refreshes <= 1:
            head = "robot view" if self.view.image_t is None else f"robot view  t {self.view.image_t:.2f} s"
            if not self.stable and self.view.render_ms is not None:
                head += f", drawn in {self.view.render_ms:.0f} ms"
            panel.update(Text(head + "\n").append_text(self.view.text()))

    # -- actions ------------------------------------------------------------------------------
    def _post(self, *cmd) -> None:
        if self.loop is not None:
            self.loop.commands.put(cmd)

    def _set(self, key: str, value) -> None:
        self._post("set", key, value)

    def action_estop(self) -> None:
        """``ctrl+e``: stop the arm now."""
        self._post("estop")

    def action_estop_key(self) -> None:
        """``e``: stop, unless a text field has the focus (then it types an e; ctrl+e stops)."""
        focused = self.focused
        if isinstance(focused, Input):
            focused.insert_text_at_cursor("e")
            return
        self._post("estop")

    def action_reset(self) -> None:
        """``r``: leave the e-stop, back to the behaviour's initial state."""
        self._post("reset")

    def action_gesture(self, key: str) -> None:
        """``m`` / ``p`` / ``w``: the gesture that key stands in for."""
        self._post("press", KEY_GESTURES[key][0])

    def action_scrub(self, direction: str) -> None:
        """``[`` / ``]``: the behaviour's ``key.scrub_back`` / ``key.scrub_forward`` (playback, stopped)."""
        self._post("press", f"key.scrub_{direction}")

    def action_page_key(self, key: str, name: str) -> None:
        """``1``-``4``: a page, from any page and any widget; inside a text field the digit is typed."""
        focused = self.focused
        if isinstance(focused, Input):
            focused.insert_text_at_cursor(key)
            return
        self.action_page(name)

    def action_page(self, name: str) -> None:
        """Show a page. Only the configure page takes the focus (its first setting): a text field
        gets it when you tab or click into it, so the page keys keep working."""
        self.query_one(TabbedContent).active = name
        if name == "configure":
            try:
                self.query_one("#setting-0").focus()
            except NoMatches:
                pass
        else:
            self.set_focus(None)

    def action_leave_field(self) -> None:
        """``escape``: leave the text field."""
        if isinstance(self.focused, Input):
            self.set_focus(None)

    def action_help(self) -> None:
        """``?``: the key help."""
        self.push_screen(HelpScreen())

    def action_save(self) -> None:
        """``ctrl+s``: save the settings to the settings folder."""
        self._post("save", self.query_one("#settings-dir", Input).value or "settings")

    def on_button_pressed(self, event: Button.Pressed) -> None:
        """The save, record and evaluate buttons."""
        bid = event.button.id
        if bid == "save":
            self.action_save()
        elif bid == "record-button":
            self.start_recording()
        elif bid == "eval-button":
            self.start_evaluation()
        elif bid == "calibrate-button":
            self.start_calibration()

    def start_recording(self) -> None:
        """Record the ``label`` for ``seconds`` into the dataset folder (bad seconds: a message)."""
        if self.loop is None:
            return
        try:
            seconds = float(self.query_one("#rec-seconds", Input).value)
        except ValueError:
            self.loop.say("not recording: seconds must be a number")
            return
        self._post(
            "record",
            self.query_one("#rec-dir", Input).value or "recordings",
            self.query_one("#rec-user", Input).value or "me",
            self.query_one("#rec-label", Input).value.strip(),
            seconds,
        )

    def start_calibration(self) -> None:
        """Calibrate the live gesture file's thresholds to the user's recordings in the dataset
        folder (labels: gesture names, or ``none``), in a worker thread; the changed thresholds go
        to the loop as settings, applied between ticks (ctrl+s saves them)."""
        if self.loop is None:
            return
        folder = Path(self.query_one("#rec-dir", Input).value or "recordings")
        user = self.query_one("#rec-user", Input).value or "me"
        out = self.query_one("#cal-note", Static)
        out.update(f"calibrating to {folder / user} ...")
        gestures = self.loop.engine.behaviour.gestures

        def work() -> None:
            from gesturefsm.errors import GesturefsmError
            from gesturefsm.hand.dataset import person_files
            from gesturefsm.learn.calibrate import calibrate, person_frames, synthetic_guard

            try:
                x, truth = person_frames(person_files(folder / user), gestures.names, where=str(folder / user))
                choice = calibrate(gestures.raw, x, truth, synthetic_guard(seeds=1))
                for threshold, value in choice.moved.items():
                    self._post("set", threshold.key, value)
                counts = ", ".join(f"{g} {int((truth == g).sum())}" for g in sorted(set(truth)))
                text = f"calibrated to {user}'s {len(truth)} frames ({counts}): " + (
                    "; ".join(f"{k} {a} -> {b}" for k, (a, b) in choice.changes.items()) or "no threshold changed"
                )
            except (GesturefsmError, ValueError) as e:
                text = f"not calibrated: {e}"
            self.call_from_thread(out.update, text)

        self.run_worker(work, thread=True, name="calibrate", group="calibrate")

    def start_evaluation(self) -> None:
        """Evaluate the gesture set on a dataset folder in a worker thread; the report shows below."""
        if self.loop is None:
            return
        folder = self.query_one("#eval-dir", Input).value.strip()
        labels = self.query_one("#eval-labels", Input).value.strip() or None
        out = self.query_one("#eval-report", Static)
        out.update(f"evaluating {folder} ...")
        gestures = self.loop.engine.behaviour.gestures

        def work() -> None:
            from gesturefsm.errors import GesturefsmError
            from gesturefsm.hand.dataset import load_label_map, scan
            from gesturefsm.learn.evaluate import evaluate_deterministic, prepare

            try:
                data = prepare(scan(folder), load_label_map(labels), set(gestures.names))
                report = evaluate_deterministic(gestures, data, "right")
                text = f"{len(data)} recordings of {folder}\n{report.text()}"
            except GesturefsmError as e:
                text = f"cannot evaluate: {e}"
            self.last_report = text
            self.call_from_thread(out.update, text)

        self.run_worker(work, thread=True, name="evaluate", group="evaluate")


def build(
    source: str = "synthetic",
    file: str | None = None,
    scenario: str | None = None,
    scene: str | None = None,
    behaviour: str | None = None,
    realtime: bool = True,
    seconds: float = 1e9,
    camera: dict | None = None,
    robot=None,
) -> tuple[LiveLoop | None, str, str | None]:
    """(loop, what the source is, problem): a bad file or a missing device is a problem to show,
    not an exception. ``source`` is synthetic, replay, leap, video or webcam[:INDEX];
    ``camera``: keyword arguments of the camera sources (camera geometry, model, width);
    ``robot`` (an interface.RobotSpec) replaces the scene's robot."""
    from gesturefsm.errors import GesturefsmError

    kind, _, index = source.partition(":")
    what = {
        "synthetic": "synthetic hand",
        "replay": f"replay {file}",
        "leap": "Leap Motion (live)",
        "video": f"video {file}",
        "webcam": f"webcam {index or 0}",
    }.get(kind, source)
    try:
        if scenario:
            from gesturefsm.scenario.runner import make_engine, make_operator
            from gesturefsm.scenario.spec import load_scenario

            sc = load_scenario(scenario)
            engine = make_engine(sc, robot=robot)
            if source == "synthetic" and not file:
                op, frames_until, _ = make_operator(sc)
                return (
                    LiveLoop(engine, frames_until, op, realtime, seconds, sc.criteria, sc.time_limit),
                    f"scenario {scenario} ({what})",
                    None,
                )
        elif source == "synthetic" and not file:
            loop, name = demo(seconds, realtime, robot)
            return loop, name, None
        else:
            from gesturefsm.machine.behaviour import load_behaviour
            from gesturefsm.machine.engine import Engine
            from gesturefsm.robot.scene import load_scene

            sc_ = load_scene(scene or shipped.path("scenes/all_tasks.yaml"))
            from gesturefsm.robot.interface import open_robot

            engine = Engine(
                load_behaviour(behaviour or shipped.path("behaviours/thesis.yaml"), sc_),
                sc_,
                open_robot(robot or sc_.robot, sc_),
            )
        if source == "leap":
            from gesturefsm.hand.leap_live import LeapLiveSource

            return LiveLoop(engine, LiveFrames(LeapLiveSource()), None, realtime, seconds), what, None
        if kind in ("video", "webcam"):
            from gesturefsm.hand.video import VideoSource, WebcamSource

            opts = dict(camera or {})
            if kind == "video":
                if not file:
                    return None, what, "--source video needs --file VIDEO"
                src = VideoSource(file, realtime=True, **opts)
            else:
                src = WebcamSource(int(index or 0), reconnect=True, **opts)
            engine.use_filter(src.default_filter)
            return LiveLoop(engine, LiveFrames(src), None, realtime, seconds), what, None
        if not file:
            return None, what, "replay needs --file RECORDING"
        from gesturefsm.hand.recording import FrameClock, load_any

        return LiveLoop(engine, FrameClock(load_any(file)[0]), None, realtime, seconds), f"replay {file}", None
    except (GesturefsmError, ValueError) as e:
        return None, what, f"cannot start: {e}"


def demo(seconds: float = 1e9, realtime: bool = True, robot=None) -> tuple[LiveLoop, str]:
    """The shipped demo: all three tasks' scene, the thesis behaviours, a simulated operator."""
    from gesturefsm.machine.behaviour import load_behaviour
    from gesturefsm.machine.engine import Engine
    from gesturefsm.robot.scene import load_scene
    from gesturefsm.scenario.operator import Operator

    from gesturefsm.robot.interface import open_robot

    scene = load_scene(shipped.path("scenes/all_tasks.yaml"))
    engine = Engine(load_behaviour(shipped.path("behaviours/thesis.yaml"), scene), scene, open_robot(robot, scene))
    script = [
        {"reach": "box_a"},
        {"pose": "grab", "seconds": 0.4},
        {"reach": "goal:box_a"},
        {"pose": "open_hand", "seconds": 0.6},
        {"reach": "button_1"},
        {"gesture": "pin"},
        {"pose": "open_hand", "seconds": 1.0},
        {"reach": "home"},
    ]
    op = Operator(script, scene, "default", 0)
    return LiveLoop(engine, op.frames_until, op, realtime=realtime, seconds=seconds), "synthetic hand (demo operator)"
