"""``gesturefsm dashboard``: what the live loop sees, recognises and does, in a terminal.

Pages (thesis 5.4): **main** (the hand, top view with the palm marker of eq. 7.8;
gestures on/off with probability bars for learned recognizers; the machine's state
path; tool, target, IK status and manipulability; joints against limits; safety;
events; per-stage latency and loop rate; the playback bar), **configure** (live
thresholds, abstention, mapping; saved as YAML), **record** (recordings into a
dataset folder; the live thresholds calibrated to one user's recordings), **evaluate** (a
confusion matrix of the live gesture file on a dataset).

The loop runs in its own thread at the sensor rate and posts a :class:`~gesturefsm.ui.messages.Ticked`
message at most ``refresh_hz`` times a second; the app keeps its snapshot in a reactive
attribute that every panel of the main page is bound to (``data_bind``), and posts commands
back, so the UI never slows the loop. Each panel is a widget of its own in
:mod:`gesturefsm.ui.widgets`; :attr:`Dashboard.MAIN_PAGE` lays them out by name. The look
is in ``dashboard.tcss`` beside this file.
"""

from __future__ import annotations

from pathlib import Path

from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.containers import Grid, Horizontal, Vertical, VerticalScroll
from textual.css.query import NoMatches
from textual.reactive import reactive
from textual.widgets import Button, Footer, Header, Input, Label, Static, TabbedContent, TabPane, Tabs

from gesturefsm.machine.settings import read_settings
from gesturefsm.ui.live import LiveLoop, Snapshot
from gesturefsm.ui.messages import Ticked
from gesturefsm.ui.widgets import panel
from gesturefsm.ui.widgets.help import HelpScreen
from gesturefsm.ui.widgets.notes import Notes
from gesturefsm.ui.widgets.problem import ProblemPanel
from gesturefsm.ui.widgets.setting import SettingSlider

# Keys that stand in for gestures: the behaviour decides what they do, as for the hand.
KEY_GESTURES = {
    "m": ("point.hold:2", "next mode (as holding point for 2 s)"),
    "p": ("pinch.onset", "pinch: play / stop the path in playback"),
    "w": ("swipe_left", "swipe left: rewind in playback, a step in iterative"),
}


class Dashboard(App):
    """The dashboard app: the main page of panels, the configure page, recording and evaluation."""

    CSS_PATH = Path(__file__).with_name("dashboard.tcss")  # beside this file, for subclasses too
    # nothing has the focus at the start: focusing a field would show its page, and keys typed
    # then would go into the field; Tab goes into a page's fields
    AUTO_FOCUS = None
    # the main page, row by row in a grid of three columns: a new panel is a module in
    # gesturefsm/ui/widgets/ and its name here
    MAIN_PAGE = (
        "hand",
        "gesture",
        "view",
        "robot",
        "joints",
        "safety",
        "log",
        "state",
        "timing",
    )
    MAIN_BAR = "playback"  # across the page, under the grid
    # the tooltips are the keys' help (the footer shows them; docs/dashboard.md's table is made of them)
    BINDINGS = [
        Binding(
            "e", "estop_key", "E-STOP", priority=True, tooltip="E-STOP, from any page (in a text field: types an e)"
        ),
        Binding("ctrl+e", "estop", "E-STOP", priority=True, show=False, tooltip="E-STOP, from anywhere, fields too"),
        Binding("r", "reset", "reset", tooltip="leave the e-stop: back to the behaviour's initial state"),
        *[
            Binding(k, f"gesture('{k}')", short, show=k == "m", tooltip=f"the {what}")
            for k, short, what in (
                ("m", "mode", "next mode, as holding point for 2 s"),
                ("p", "play/stop", "pinch gesture: play / stop the path (playback mode)"),
                ("w", "rewind", "swipe-left gesture: rewind the path (playback), a step back (iterative)"),
            )
        ],
        Binding(
            "left_square_bracket",
            "scrub('back')",
            "scrub -",
            show=False,
            tooltip="scrub the path back (playback, stopped)",
        ),
        Binding(
            "right_square_bracket",
            "scrub('forward')",
            "scrub +",
            show=False,
            tooltip="scrub the path forward (playback, stopped)",
        ),
        *[
            Binding(
                k, f"page_key('{k}', '{name}')", name, priority=True, tooltip=f"the {name} page (in a field: types {k})"
            )
            for k, name in (("1", "main"), ("2", "configure"), ("3", "record"), ("4", "evaluate"))
        ],
        *[
            Binding(f"f{i}", f"page('{name}')", name, priority=True, show=False, tooltip=f"the {name} page, fields too")
            for i, name in enumerate(("main", "configure", "record", "evaluate"), 1)
        ],
        Binding("escape", "leave_field", "leave the field", show=False, tooltip="leave a text field"),
        Binding(
            "ctrl+s",
            "save",
            "save settings",
            show=False,
            tooltip="save the settings as YAML (the configure page's folder)",
        ),
        Binding("question_mark", "help", "help", tooltip="the key help (escape closes it)"),
        Binding("q", "quit", "quit", tooltip="quit (exit code 2 if the source could not start)"),
    ]

    snapshot: reactive[Snapshot | None] = reactive(None, init=False)  # the loop's latest tick
    messages: reactive[tuple[str, ...]] = reactive((), init=False)  # what commands did
    error: reactive[str | None] = reactive(None, init=False)  # why the loop stopped, if it failed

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
        ``robot_view``: draw the scene, where the robot has a renderer (bench/robot_view.py compares)."""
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
        self.robot_view = robot_view
        self.view = None  # the robot view (ui/robotview.py), where the robot has a renderer
        if loop is not None and robot_view:
            renderer = loop.engine.renderer()
            if renderer is not None:
                from gesturefsm.ui.robotview import RobotView

                self.view = RobotView(renderer)

    @property
    def exit_problem(self) -> str | None:
        """Why the dashboard ran nothing, or why its loop stopped (the CLI then exits 2)."""
        return self.problem or (self.loop.error if self.loop is not None else None)

    # -- layout ---------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        """The pages: main (the panels, or the problem), configure, record and evaluate."""
        yield Header(show_clock=False)
        with TabbedContent(initial="main"):
            with TabPane("main", id="main"):
                if self.problem:
                    yield ProblemPanel(self.source, self.problem)
                else:
                    with Grid(id="panels"):
                        for name in self.MAIN_PAGE:
                            yield self._panel(name)
                    yield self._panel(self.MAIN_BAR)
            with TabPane("configure", id="configure"):
                with VerticalScroll():
                    for i, s in enumerate(self.settings):
                        yield SettingSlider(s, self._set, id=f"setting-{i}")
                    with Horizontal(classes="row"):
                        yield Input(
                            self.settings_dir, placeholder="folder for gestures.yaml + mapping.yaml", id="settings-dir"
                        )
                        yield Button("save (ctrl+s)", id="save")
                    yield Notes(3, id="config-note").data_bind(Dashboard.messages)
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
                    yield Notes(6, id="rec-note").data_bind(Dashboard.messages)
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

    def _panel(self, name: str):
        """The panel of that name, bound to the app's reactives it draws."""
        cls = panel(name)
        return cls(stable=self.stable).data_bind(**{b: getattr(Dashboard, b) for b in cls.BINDS})

    def on_mount(self) -> None:
        """Start the robot view and the live loop (in a worker thread), which posts its ticks."""
        for tabs in self.query(Tabs):  # Tab goes into a page's fields, not to the tab strip
            tabs.can_focus = False
        if self.stable:  # a blinking cursor would make every snapshot differ
            for field in self.query(Input):
                field.cursor_blink = False
        self.title = "gesturefsm"
        self.sub_title = f"source: {self.source}"
        if self.loop is not None:
            if self.view is not None:  # an observer before the loop starts: it copies the scene's state
                self.view.start()
                self.loop.engine.observers.append(self.view.observe)
            self.loop.listen(self._loop_moved, self.refresh_hz)
            self.run_worker(self.loop.run, thread=True, exclusive=True, name="live-loop", group="loop")

    def on_unmount(self) -> None:
        """Stop the live loop and the robot view."""
        if self.loop is not None:
            self.loop.stop()
        if self.view is not None:
            self.view.close()

    def _loop_moved(self) -> None:
        """(The loop's thread.) Tell the app what the loop did."""
        loop = self.loop
        self.post_message(Ticked(loop.snapshot, tuple(loop.messages), loop.error))

    def on_ticked(self, message: Ticked) -> None:
        """The loop moved on: the panels bound to these draw it."""
        self.refreshes += 1
        self.messages = message.messages
        self.error = message.error
        if message.snapshot is not None:
            self.snapshot = message.snapshot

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
    source="synthetic",
    file: str | None = None,
    scenario: str | None = None,
    scene: str | None = None,
    behaviour: str | None = None,
    realtime: bool = True,
    seconds: float = 1e9,
    camera: dict | None = None,
    robot=None,
    observers=(),
    models=(),
    arm: str | None = None,
) -> tuple[LiveLoop | None, str, str | None]:
    """(loop, what the source is, problem): a bad file or a missing device is a problem to show,
    not an exception. ``source`` is a :class:`~gesturefsm.hand.source.SourceSpec` or its name
    (synthetic, replay, leap, video or webcam[:INDEX]; then ``camera``: the camera sources' camera
    geometry, model, width and complexity); the synthetic hand without a ``file`` is the demo's
    operator, or the scenario's. ``robot`` (an robotspec.RobotSpec) replaces the scene's robot.
    ``models``: trained model folders, each in place of the part of the recognizer it gives.
    ``arm``: a shipped arm's name or an arm file, in place of the scenario's or the robot's.
    ``observers`` (:class:`~gesturefsm.observers.ObserverSpec`) see the session; the loop's
    :meth:`~gesturefsm.ui.live.LiveLoop.finish_observers` writes what they kept."""
    from gesturefsm.errors import GesturefsmError
    from gesturefsm.hand.source import SourceSpec, file_source
    from gesturefsm.pipeline import PipelineSpec, build as build_pipeline

    if isinstance(source, str):
        kind, _, index = source.partition(":")
        source = SourceSpec(kind, file, index=int(index or 0) if index.isdigit() else 0, **(camera or {}))
    if source.name == "synthetic" and source.file:  # a file given alone: a video or a recording
        source.name = file_source(source.file)
    from gesturefsm.hand.source import is_camera

    if is_camera(source.name):
        source.realtime = source.reconnect = True  # the dashboard runs on the wall clock
    what = source.label
    hand = None if source.name == "synthetic" and not source.file else source
    if hand is not None and hand.file and Path(hand.file).suffix.lower() in (".yaml", ".yml"):
        return (
            None,
            what,
            f"cannot start: {hand.file}: --file takes a recording (.npz, .json, SHREC'17 .txt) or a video; "
            "a behaviour goes with --behaviour FILE, a scenario with --scenario FILE",
        )
    if hand is not None and hand.name == "replay" and not hand.file:
        return None, what, "replay needs --file RECORDING"
    if hand is None and scenario is not None:  # the scenario's own operator and criteria
        what = f"scenario {scenario} ({what})"
    title = what if hand is not None or scenario is not None else None  # else the demo's own
    spec = PipelineSpec(
        hand,
        scenario,
        scene,
        behaviour,
        robot,
        paced=True,
        observers=list(observers),
        title=title,
        models=list(models),
        arm=arm,
    )
    try:
        pipe = build_pipeline(spec)
    except (GesturefsmError, ValueError) as e:
        return None, what, f"cannot start: {e}"
    sc = pipe.scenario if hand is None else None  # a hand of the user's own: the scenario's engine, not its criteria
    if sc is None and hand is None:
        what = pipe.what
    criteria, limit = (sc.criteria, sc.time_limit) if sc is not None else ((), None)
    loop = LiveLoop(pipe.engine, pipe.frames_until, pipe.operator, realtime, seconds, criteria, limit, pipe.observers)
    return loop, what, None


def demo(seconds: float = 1e9, realtime: bool = True, robot=None) -> tuple[LiveLoop, str]:
    """The shipped demo: all three tasks' scene, the thesis behaviours, a simulated operator."""
    loop, what, _ = build(realtime=realtime, seconds=seconds, robot=robot)
    return loop, what
