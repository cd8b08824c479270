"""A run as a Rerun recording (``.rrd``): the arm, the tool, the scene, the hands, the gestures
and the machine on the simulated timeline, for ``--rerun FILE.rrd`` and ``gesturefsm view``.

The recorder is an observer. The loop hands it each :class:`~gesturefsm.machine.engine.Tick`
(or, without an engine, each hand frame with what the recognizer made of it); it copies the
few arrays that may change later and queues them. Its own thread turns the queue into Rerun
data in batches (one column send per entity for a batch of ticks), so the loop never waits
for it. It reads what the tick carries and never commands anything.

Entities: ``<robot>/...`` the arm from its URDF (its meshes, static; ``lbr_iiwa`` for the iiwa,
``panda`` for the Panda: the URDF's robot name) moved by one transform per joint under
``robot/joints``; ``scene/...`` the table, the workspace box, the
objects, the tool's commanded and reached points and its path; ``hands/<side>`` the 21
landmarks, bones coloured by the selected gesture, and the palm frame; ``gestures/<side>/...``
per gesture its on/off and probability, ``unknown`` for abstentions; ``machine/state``,
``machine/events``, ``safety`` and ``criteria`` as text logs (``safety/*`` and ``criteria/*``
also as series). Timelines: ``sim`` (simulated seconds) and ``wall`` (when it happened).

It is the ``rerun`` observer of :mod:`gesturefsm.observers` (option ``name``: the recording's
name in the viewer, default what the run is).
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gesturefsm.errors import ConfigError
from gesturefsm.hand.frame import SIDES
from gesturefsm.observers import ObservedRun, ObserverKind, ObserverSpec

VIZ_MISSING = "--rerun needs the viz extra: pip install 'gesturefsm[viz]'"
APP_ID = "gesturefsm"
# ticks per column send: 10 s of a 100 Hz loop. Rerun's Python costs mostly by the send, not the row:
# 1000 rows a send cost the writer 50 us a tick, 200 rows 90 us (pick_place, a 2-core x86-64)
BATCH = 1000
PICTURES = 8  # camera pictures handed to the thread at most at once
NO_GESTURE = ("none", "no_hand")
# where the operator's hand is drawn: the sensor frame (x right, y up, z towards the person)
# turned to face the arm across the table (its x right -> world +y, y up -> +z, z -> +x)
SENSOR_TO_WORLD = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
PALETTE = [
    (230, 25, 75),
    (60, 180, 75),
    (255, 225, 25),
    (0, 130, 200),
    (245, 130, 48),
    (145, 30, 180),
    (70, 240, 240),
    (240, 50, 230),
    (210, 245, 60),
    (250, 190, 212),
    (0, 128, 128),
    (170, 110, 40),
]
GREY = (160, 160, 160)
# the 21 landmarks: the wrist, then each finger's mcp, pip, dip and tip (thumb first)
BONE_STRIPS = [[0, 1 + 4 * f, 2 + 4 * f, 3 + 4 * f, 4 + 4 * f] for f in range(5)]


def import_rerun():
    """The ``rerun`` module, or a :class:`ConfigError` saying which extra brings it."""
    try:
        import rerun
    except ImportError:
        raise ConfigError(VIZ_MISSING, "--rerun") from None
    return rerun


def check_output(path: str, flag: str = "--rerun") -> None:
    """Refuse, before the run starts, an output that is not ``.rrd`` or whose folder is missing."""
    import os

    p = Path(path)
    if p.suffix != ".rrd":
        raise ConfigError(f"{path}: a Rerun recording ends in .rrd", flag)
    if not p.parent.is_dir():
        raise ConfigError(f"{path}: no folder {p.parent}", flag)
    if p.is_dir():
        raise ConfigError(f"{path} is a folder; give a file name", flag)
    if not os.access(p if p.exists() else p.parent, os.W_OK):
        raise ConfigError(f"{path}: not writable here", flag)
    import_rerun()


def landmarks(hand) -> np.ndarray:
    """A hand's 21 landmarks (sensor frame, m): the wrist (the palm where the source has no wrist),
    then each finger's mcp, pip, dip and tip."""
    wrist = hand.wrist if np.isfinite(hand.wrist).all() else hand.palm_position
    return np.vstack([wrist[None], hand.joints[:, 1:].reshape(20, 3)])


def gesture_colour(name: str, names: list[str]) -> tuple[int, int, int]:
    """The colour a gesture's bones and series are drawn in (grey for none and no hand)."""
    if name in NO_GESTURE or name not in names:
        return GREY
    return PALETTE[names.index(name) % len(PALETTE)]


@dataclass
class Sample:
    """What one tick (or one hand frame) showed, copied off the loop: the recorder's queue item."""

    t: float
    wall: float
    hands: dict  # side -> (21, 3) landmarks, (3, 3) palm position, normal, direction
    selected: dict  # side -> gesture
    active: dict  # side -> {gesture: on}
    probabilities: dict  # side -> {class: p}
    events: list  # GestureEvent
    robot: dict | None = None  # what only an engine's tick has (joints, tool, state, ...)
    notes: list = field(default_factory=list)
    camera: object = None  # a camera source's Frame (its image and pixel landmarks)


def sample_of_tick(tick) -> Sample:
    """A :class:`Sample` of an engine tick (the arrays the tick shares with the loop copied)."""
    return Sample(
        tick.t,
        time.time(),
        {s: _hand_arrays(h) for s, h in tick.hands.items()},
        dict(tick.selected),
        tick.active,
        tick.probabilities,
        list(tick.events),
        {
            "joints": None if tick.joints is None else np.array(tick.joints, dtype=float),
            "q": tick.q,
            "target": tick.target,
            "tool": np.array(tick.tool, dtype=float),
            "state": tick.state,
            "triggers": list(tick.triggers),
            "safety": dict(tick.safety),
            "objects": {k: np.array(v, dtype=float) for k, v in tick.objects.items()},
            "held": getattr(tick.held, "name", tick.held),
            "workspace": tick.workspace,
            "manipulability": tick.manipulability,
        },
        list(tick.notes),
        tick.camera,
    )


def _hand_arrays(hand) -> tuple[np.ndarray, np.ndarray]:
    return landmarks(hand).copy(), np.array([hand.palm_position, hand.palm_normal, hand.palm_direction])


class RerunRecorder:
    """Writes one run to ``path`` (``.rrd``) from its own thread; call it with each tick,
    :meth:`judged` with criteria outcomes, :meth:`finish` at the end (it drains the queue)."""

    def __init__(
        self, path: str, name: str = "run", gestures: list[str] | None = None, engine=None, camera: bool = False
    ):
        """``gestures``: the names whose series the recording has (their colours follow this
        order); ``engine``: the run's engine, whose scene, arm and workspaces are logged once;
        ``camera``: the source is a camera, whose pictures the layout shows."""
        rr = import_rerun()
        self.rr = rr
        self.path = str(path)
        self.names = list(gestures or [])
        self.rec = rr.RecordingStream(APP_ID, recording_id=None)
        # Rerun's URDF loader roots the arm at the URDF's robot name: the layout shows that arm
        arm = engine.arm.model.urdf.name if engine is not None else None
        self.replaced = Path(self.path).exists()  # said when the run tells what it wrote
        try:
            self.rec.save(self.path, default_blueprint=self.blueprint(camera, arm))
        except RuntimeError as e:  # Rerun's own: the file cannot be written (a full disk, /dev/full)
            raise ConfigError(f"{self.path}: cannot write the recording: {str(e).splitlines()[0]}", "--rerun") from None
        self.rec.send_recording_name(name)
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._batch: list[Sample] = []
        self._last: dict = {}
        self._path_seg = 0
        self._pending: list = []  # the loop's samples (and criteria judged) not yet handed to the thread
        self._stamp: tuple | None = None
        self._pictures = 0  # camera pictures among the pending samples
        self._joints = []
        self._ws = {}
        self.samples = 0
        self.loop_s = 0.0  # what queueing cost the loop's thread, s
        self.thread_cpu_s = 0.0  # the recorder thread's CPU time, s (known once it finished)
        self.error: str | None = None
        far = 0.0
        if engine is not None:
            self._static(engine)
            tb = engine.scene.table
            far = tb.center[0] + tb.size[0] / 2 + 0.35  # across the table from the arm, where a person stands
        self.rec.log("hands", rr.Transform3D(translation=[far, 0.0, 0.0], mat3x3=SENSOR_TO_WORLD), static=True)
        self._thread = threading.Thread(target=self._work, name="rerun-recorder", daemon=True)
        self._thread.start()

    # -- on the loop's thread: copy and queue, nothing more -----------------------------------
    def __call__(self, tick) -> None:
        """Queue one engine tick."""
        c0 = time.perf_counter()
        self._add(sample_of_tick(tick))
        self.loop_s += time.perf_counter() - c0

    def _add(self, sample: Sample | tuple) -> None:
        # handed over a batch at a time: waking the thread every tick made the loop wait for the
        # interpreter lock behind it each time (0.8 ms a tick on a loaded 2-core machine)
        self._pending.append(sample)
        if getattr(sample, "camera", None) is not None:
            self._pictures += 1
        # camera pictures are large: a few at a time, so a batch holds no more than a few MB
        if len(self._pending) >= BATCH or self._pictures >= PICTURES:
            self._queue.put(self._pending)
            self._pending, self._pictures = [], 0

    def frame(self, t: float, processed: dict, recs: dict | None = None, events=(), camera=None) -> None:
        """Queue one hand frame without an engine: ``processed`` side -> ProcessedFrame, ``recs``
        side -> the recognizer's result for it (None: the hand stage only), ``camera`` the source's
        Frame when it has an image."""
        recs = recs or {}
        self._add(
            Sample(
                t,
                time.time(),
                {s: _hand_arrays(pf.hand) for s, pf in processed.items() if pf.hand is not None},
                {s: r.top for s, r in recs.items()},
                {s: dict(zip(r.names, r.active.tolist())) for s, r in recs.items()},
                {
                    s: dict(zip(r.names, r.probabilities.tolist()))
                    for s, r in recs.items()
                    if r.probabilities is not None
                },
                list(events),
                camera=camera if camera is not None and camera.image is not None else None,
            )
        )

    def judged(self, t: float, outcomes, final: bool = False) -> None:
        """Queue criteria as the runner judged them at ``t`` (``final``: the run's verdict)."""
        self._add(("judged", t, time.time(), [(o.criterion, o.ok, o.why, o.checked) for o in outcomes], final))

    def finish(self) -> str:
        """Write what is queued, close the file (the loop has stopped: this may wait); the line
        that tells the user where. A problem the thread met is logged as a warning: the run
        itself is not lost for it."""
        self._queue.put(self._pending)
        self._pending, self._pictures = [], 0
        self._queue.put(None)
        self._thread.join()
        self.rec.flush()
        self.rec.disconnect()
        if self.error:
            logging.getLogger(__name__).warning("%s: recording incomplete: %s", self.path, self.error)
        again = ", replacing the one there" if self.replaced else ""
        return f"wrote {self.path} (gesturefsm view {self.path}{again})"

    # -- the recorder's thread ------------------------------------------------------------------
    def _work(self) -> None:
        while True:
            item = self._queue.get()
            try:
                if item is None:
                    self._flush()
                    self.thread_cpu_s = time.thread_time()
                    return
                for x in item:  # in the loop's order: criteria as judged between ticks
                    if isinstance(x, tuple):
                        self._criteria(*x[1:])
                    else:
                        self._discrete(x)
                self._batch = [x for x in item if isinstance(x, Sample)]
                self.samples += len(self._batch)
                self._flush()
            except Exception as e:  # a recording problem must not stop the run: said at the end
                self.error = self.error or f"{type(e).__name__}: {e}"
                self._batch = []

    def _at(self, t: float, wall: float) -> None:
        self.rec.set_time("sim", duration=t)
        self.rec.set_time("wall", timestamp=wall)

    def _log(self, entity: str, *what) -> None:
        """Log at the current sample's time, set only when a sample logs something (most do not)."""
        if self._stamp is not None:
            self._at(*self._stamp)
            self._stamp = None
        self.rec.log(entity, *what)

    def _text(self, entity: str, text: str, level: str = "INFO") -> None:
        self._log(entity, self.rr.TextLog(text, level=level))

    def _discrete(self, s: Sample) -> None:
        """What changes now and then: logged as it happens (transitions, events, safety, holds)."""
        rr, last = self.rr, self._last
        self._stamp = (s.t, s.wall)
        for e in s.events:
            if e.kind in ("onset", "offset"):
                self._text("machine/events", str(e).strip(), "DEBUG" if e.gesture in NO_GESTURE else "INFO")
        for side in SIDES:
            sel = s.selected.get(side)
            if sel == "unknown" and last.get(("sel", side)) != "unknown":
                self._text("machine/events", f"{s.t:8.3f} {side:5s} abstained (unknown)", "DEBUG")
            last[("sel", side)] = sel
            if side not in s.hands and last.get(("hand", side)):
                self._log(f"hands/{side}", rr.Clear(recursive=True))
            last[("hand", side)] = side in s.hands
        for kind, text in s.notes:
            self._text("machine/events", f"{s.t:8.3f} {kind:5s} {text}", "DEBUG")
        if s.camera is not None:
            self._camera(s)
        r = s.robot
        if r is None:
            return
        if r["state"] != last.get("state"):
            why = ", ".join(r["triggers"]) or "start"
            before = last.get("state")
            self._text("machine/state", f"{before} -> {r['state']} on {why}" if before else f"{r['state']} ({why})")
            last["state"] = r["state"]
        for k, on in r["safety"].items():
            if bool(on) != last.get(("safety", k), False):
                self._text("safety", f"{k} {'on' if on else 'off'} at {s.t:.2f} s", "WARN" if on else "INFO")
                self._log(f"safety/{k}", rr.Scalars(float(bool(on))))
                last[("safety", k)] = bool(on)
        if r["held"] != last.get("held"):
            before = last.get("held")
            self._text("scene/tool/holds", f"attached {r['held']}" if r["held"] else f"released {before}", "INFO")
            for name in (before, r["held"]):
                if name and name in self._ws.get("boxes", {}):
                    colour = (250, 160, 40) if name == r["held"] else (50, 130, 230)
                    self._log(f"scene/objects/{name}", rr.Boxes3D.from_fields(colors=[colour]))
            last["held"] = r["held"]
        if r["workspace"] != last.get("workspace") and r["workspace"] in self._ws.get("spaces", {}):
            c, half = self._ws["spaces"][r["workspace"]]
            self._log(
                "scene/workspace",
                rr.Boxes3D(
                    centers=[c], half_sizes=[half], labels=[f"workspace {r['workspace']}"], colors=[(90, 200, 90)]
                ),
            )
            last["workspace"] = r["workspace"]

    def _camera(self, s: Sample) -> None:
        """The camera's picture (JPEG) with each hand's landmarks and bones over it."""
        rr = self.rr
        self._log("camera/image", rr.Image(s.camera.image).compress(jpeg_quality=75))
        pixels = s.camera.pixels or {}
        for side in SIDES:
            if side not in pixels:
                if self._last.get(("pixels", side)):
                    self._log(f"camera/image/{side}", rr.Clear(recursive=True))
                self._last[("pixels", side)] = False
                continue
            uv = pixels[side]
            colour = gesture_colour(self._last.get(("sel", side)) or "none", self.names)
            self._log(f"camera/image/{side}/landmarks", rr.Points2D(uv, colors=[colour], radii=2.0))
            self._log(f"camera/image/{side}/bones", rr.LineStrips2D([uv[c] for c in BONE_STRIPS], colors=[colour]))
            self._last[("pixels", side)] = True

    def _criteria(self, t: float, wall: float, outcomes: list, final: bool) -> None:
        self._at(t, wall)
        for name, ok, why, checked in outcomes:
            if not final and not ok:
                continue  # a failure criterion that does not hold yet: nothing happened
            verdict = ("ok" if ok else "FAILED") if checked else "NOT CHECKED"
            what = "criterion" if final else "failure criterion"
            self._text("criteria", f"{what} [{verdict}] {name}: {why}", "INFO" if ok == final else "ERROR")
            self.rec.log(f"criteria/{_part(name)}", self.rr.Scalars(float(ok)))

    def _flush(self) -> None:
        """One batch of samples as columns: one send per entity."""
        batch, self._batch = self._batch, []
        if not batch:
            return
        t = np.array([s.t for s in batch])
        wall = np.array([s.wall for s in batch])
        self._columns_of(batch, t, wall)
        self._hands(batch, t, wall)
        if batch[0].robot is not None:
            self._robot(batch, t, wall)

    def _index(self, t, wall):
        rr = self.rr
        return [rr.TimeColumn("sim", duration=t), rr.TimeColumn("wall", timestamp=wall)]

    def _columns_of(self, batch: list[Sample], t, wall) -> None:
        """Per gesture and side: on/off and probability; ``unknown`` when the recognizer abstained."""
        for side in SIDES:
            names = sorted({g for s in batch for g in s.active.get(side, {})})
            for g in names:
                on = [float(s.active[side][g]) if g in s.active.get(side, {}) else np.nan for s in batch]
                self._series(f"gestures/{side}/on/{_part(g)}", t, wall, on)
            probs = sorted({g for s in batch for g in s.probabilities.get(side, {})})
            for g in probs:
                p = [s.probabilities[side].get(g, np.nan) if side in s.probabilities else np.nan for s in batch]
                self._series(f"gestures/{side}/p/{_part(g)}", t, wall, p)
            if any(side in s.selected for s in batch):
                unk = [float(s.selected.get(side) == "unknown") for s in batch]
                self._series(f"gestures/{side}/unknown", t, wall, unk)

    def _series(self, entity: str, t, wall, values) -> None:
        rr = self.rr
        if entity not in self._last.setdefault("series", set()):
            name = entity.rsplit("/", 1)[-1]
            colour = gesture_colour(name, self.names) if "/on/" in entity or "/p/" in entity else GREY
            self.rec.log(entity, rr.SeriesLines(colors=[colour], names=[name]), static=True)
            self._last["series"].add(entity)
        self.rec.send_columns(entity, indexes=self._index(t, wall), columns=rr.Scalars.columns(scalars=values))

    def _hands(self, batch: list[Sample], t, wall) -> None:
        """Each hand: its 21 landmarks, five bone strips in the selected gesture's colour, the palm frame."""
        rr = self.rr
        for side in SIDES:
            rows = [(i, s.hands[side], s.selected.get(side, "none")) for i, s in enumerate(batch) if side in s.hands]
            if not rows:
                continue
            idx = [i for i, _, _ in rows]
            n = len(rows)
            pts = np.concatenate([lm for _, (lm, _), _ in rows])
            colours = [gesture_colour(g, self.names) for _, _, g in rows]
            index = self._index(t[idx], wall[idx])
            self.rec.send_columns(
                f"hands/{side}/landmarks",
                indexes=index,
                columns=rr.Points3D.columns(positions=pts, colors=np.repeat(colours, 21, axis=0)).partition([21] * n),
            )
            strips = np.stack([lm[BONE_STRIPS] for _, (lm, _), _ in rows]).reshape(-1, 5, 3)  # one array: fast
            self.rec.send_columns(
                f"hands/{side}/bones",
                indexes=index,
                columns=rr.LineStrips3D.columns(strips=strips, colors=np.repeat(colours, 5, axis=0)).partition([5] * n),
            )
            palm = np.array([p for _, (_, p), _ in rows])  # (n, 3, 3): position, normal, direction
            side_axis = np.cross(palm[:, 2], palm[:, 1])
            origins = np.repeat(palm[:, 0], 3, axis=0)
            vectors = 0.05 * np.stack([palm[:, 2], palm[:, 1], side_axis], axis=1).reshape(-1, 3)
            self.rec.send_columns(
                f"hands/{side}/palm",
                indexes=index,
                columns=rr.Arrows3D.columns(
                    origins=origins, vectors=vectors, colors=np.tile([(255, 0, 0), (0, 0, 255), (0, 200, 0)], (n, 1))
                ).partition([3] * n),
            )

    def _robot(self, batch: list[Sample], t, wall) -> None:
        """The arm's joints, the tool's commanded and reached points and path, the objects' poses."""
        rr = self.rr
        index = self._index(t, wall)
        q = np.array([s.robot["joints"] if s.robot["joints"] is not None else s.robot["q"] for s in batch])
        for i, joint in enumerate(self._joints):
            self.rec.send_columns(
                f"robot/joints/{joint.name}", indexes=index, columns=joint.compute_transform_columns(q[:, i])
            )
        tool = np.array([s.robot["tool"] for s in batch])
        target = np.array([s.robot["target"] for s in batch])
        self.rec.send_columns(
            "scene/tool/reached", indexes=index, columns=rr.Points3D.columns(positions=tool).partition([1] * len(batch))
        )
        self.rec.send_columns(
            "scene/tool/commanded",
            indexes=index,
            columns=rr.Points3D.columns(positions=target).partition([1] * len(batch)),
        )
        # the path so far: one strip per batch, each its own entity, so every segment logged before
        # the time cursor shows and none after it
        prev = self._last.get("tool")
        seg = tool if prev is None else np.vstack([prev[None], tool])
        self._at(batch[-1].t, batch[-1].wall)
        self.rec.log(f"scene/tool/path/{self._path_seg:05d}", rr.LineStrips3D([seg], colors=[(250, 160, 40)]))
        self._path_seg += 1
        self._last["tool"] = tool[-1]
        self._series("robot/manipulability", t, wall, [s.robot["manipulability"] for s in batch])
        for name in sorted({k for s in batch for k in s.robot["objects"]}):
            rows = [(i, s.robot["objects"][name]) for i, s in enumerate(batch) if name in s.robot["objects"]]
            idx = [i for i, _ in rows]
            self.rec.send_columns(
                f"scene/objects/{name}",
                indexes=self._index(t[idx], wall[idx]),
                columns=rr.Transform3D.columns(translation=np.array([p for _, p in rows])),
            )

    # -- once, before the first tick -------------------------------------------------------
    def _static(self, engine) -> None:
        """The arm (URDF meshes), the table, drawers and buttons, the boxes' shapes, the workspaces,
        where the hands are drawn."""
        from rerun.urdf import UrdfTree

        rr, rec, scene = self.rr, self.rec, engine.scene
        model = engine.arm.model
        urdf = model.urdf_file()  # the arm as simulated: its meshes found, its mount and tool added
        rec.log_file_from_path(urdf, static=True)
        tree = UrdfTree.from_file_path(urdf)
        # the URDF's root link is the robot's base frame, which is the world here
        rec.log("robot/base", rr.Transform3D(parent_frame="tf#/", child_frame=tree.root_link().name), static=True)
        by_name = {j.name: j for j in tree.joints()}
        self._joints = [by_name[name] for name in model.joint_names]
        tb = scene.table
        rec.log(
            "scene/table",
            rr.Boxes3D(centers=[tb.center], half_sizes=[tb.size / 2], colors=[(150, 125, 100)], fill_mode="solid"),
            static=True,
        )
        self._ws = {
            "boxes": {b.name: b for b in scene.boxes},
            "spaces": {
                n: (w.box_start + w.box_size / 2, w.box_size / 2) for n, w in engine.ctx.mapping.workspaces.items()
            },
        }
        for b in scene.boxes:
            rec.log(
                f"scene/objects/{b.name}",
                rr.Boxes3D(half_sizes=[b.size / 2], labels=[b.name], colors=[(50, 130, 230)], fill_mode="solid"),
                static=True,
            )
            rec.log(f"scene/objects/{b.name}", rr.Transform3D(translation=b.position))
            if b.goal is not None:
                rec.log(
                    f"scene/goals/{b.name}",
                    rr.Boxes3D(centers=[b.goal.center], half_sizes=[b.goal.size / 2], colors=[(60, 200, 60)]),
                    static=True,
                )
        for d in scene.drawers:
            rec.log(
                f"scene/drawers/{d.name}",
                rr.Boxes3D(
                    centers=[d.position + d.axis_vec * (-d.size[0] / 2) + [0, 0, d.size[2] / 2]],
                    half_sizes=[np.abs(_yawed(d.size, d.axis_vec)) / 2],
                    labels=[d.name],
                    colors=[(120, 120, 120)],
                ),
                static=True,
            )
        for b in scene.buttons:
            rec.log(
                f"scene/buttons/{b.name}",
                rr.Boxes3D(
                    centers=[b.position + [0, 0, b.size / 4]],
                    half_sizes=[[b.size / 2, b.size / 2, b.size / 4]],
                    labels=[b.name],
                    colors=[(200, 40, 40)],
                    fill_mode="solid",
                ),
                static=True,
            )

    def blueprint(self, camera: bool = False, arm: str | None = None):
        """The layout a person sees on opening the file: the 3-D scene big (with the arm whose URDF
        names its robot ``arm``), and beside it the camera's picture (for a camera source), the
        gesture series, the machine's state log and the events."""
        import rerun.blueprint as rrb

        scene = rrb.Spatial3DView(
            name="scene",
            origin="/",
            contents=["+ /scene/**", "+ /hands/**"]
            + ([f"+ /{arm}/**", f"- /{arm}/collision_geometries/**"] if arm else []),
            # from beside the table: the arm on the left, the operator's hand on the right
            eye_controls=rrb.EyeControls3D(position=[1.0, -1.45, 0.85], look_target=[0.75, 0.0, 0.2], eye_up=[0, 0, 1]),
        )
        views = [
            rrb.TimeSeriesView(name="gestures", origin="/gestures"),
            rrb.TextLogView(name="machine", contents=["+ /machine/state", "+ /safety", "+ /criteria"]),
            rrb.TextLogView(name="events", contents=["+ /machine/events", "+ /scene/tool/holds"]),
        ]
        shares = [2, 1, 1]
        if camera:
            views.insert(0, rrb.Spatial2DView(name="camera", origin="/camera/image"))
            shares.insert(0, 2)
        side = rrb.Vertical(*views, row_shares=shares)
        return rrb.Blueprint(
            rrb.Horizontal(scene, side, column_shares=[3, 2]),
            rrb.TimePanel(timeline="sim", state="collapsed"),
            collapse_panels=True,
        )


def _yawed(size: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """A drawer's (depth, width, height) as world (x, y, z) extents for its slide axis."""
    return np.array([size[0], size[1], size[2]]) if abs(axis[0]) >= abs(axis[1]) else np.array(size[[1, 0, 2]])


def _part(name: str) -> str:
    """A name as one entity-path part (criteria are sentences)."""
    import re

    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "_"


class RecordingRecognizer:
    """A recognizer whose every update is also handed to a recorder with the frame's hands: how a
    recording sees ``gesturefsm recognize`` (no engine) without the trace changing."""

    def __init__(self, recognizer, recorder: RerunRecorder):
        self.inner, self.recorder = recognizer, recorder
        self.camera = None

    def update(self, t: float, processed: dict, memory, **kw) -> dict:
        """The inner recognizer's results, recorded."""
        recs = self.inner.update(t, processed, memory, **kw)
        camera, self.camera = self.camera, None
        self.recorder.frame(t, processed, recs, [e for r in recs.values() for e in r.events], camera)
        return recs

    def frames(self, source):
        """``source``'s frames, each kept for the update it comes to (its picture, for a camera)."""
        for frame in source:
            self.camera = frame
            yield frame

    def __getattr__(self, name):
        return getattr(self.inner, name)


def recorder_for(path: str, name: str, camera: bool = False):
    """``observe(engine)`` for :func:`gesturefsm.runs.runner.run`: a recorder of that run
    (``camera``: its hands come from a camera, whose pictures it shows)."""

    def observe(engine) -> RerunRecorder:
        return RerunRecorder(path, name, engine.behaviour.gestures.names, engine, camera)

    return observe


def _open_observer(spec: ObserverSpec, run: ObservedRun) -> RerunRecorder:
    # option name: the recording's name in the viewer (default: what the run is)
    return RerunRecorder(spec.file, spec.options.get("name", run.what), run.gestures, run.engine, run.camera)


# the entry point gesturefsm.observers:rerun
OBSERVER = ObserverKind(_open_observer, lambda spec: check_output(spec.file, spec.where))


def viewer_command(path: str, web: bool = False) -> list[str]:
    """The command that opens ``path`` in Rerun's viewer (native, or served to a browser with
    ``web``); a :class:`ConfigError` saying how to get one where there is none, or, for the
    native viewer, where there is no display."""
    import os
    import shutil
    import sys

    p = Path(path)
    if not p.is_file():
        raise ConfigError("no such file", path)
    if p.suffix != ".rrd":
        raise ConfigError("not a Rerun recording (.rrd)", path)
    beside = Path(sys.executable).parent / "rerun"  # the venv's, when it is not on PATH
    exe = shutil.which("rerun") or (str(beside) if beside.is_file() else None)
    if exe is None:
        raise ConfigError(
            "no Rerun viewer installed: pip install 'gesturefsm[viz]' brings one (the rerun command)", path
        )
    if web:
        return [exe, "--web-viewer", str(p)]
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ConfigError(
            "the viewer needs a display (DISPLAY is not set): gesturefsm view --web serves it to a browser", path
        )
    return [exe, str(p)]
