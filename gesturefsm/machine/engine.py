"""The live loop: frames in, robot motion out, one control tick at a time.

source -> hand pipeline -> recognizer -> debounce / safety -> machine -> motion
-> controller -> the arm, with the robot's events fed back to the machine.
Observers (logs, the dashboard) get a :class:`Tick` after each step: it carries
all they show, so they never reach into the loop. What a person may ask of the
loop from outside (an e-stop, a reset, a key standing in for a gesture, a live
setting) goes through the engine's command methods, from the loop's thread,
between ticks.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from collections.abc import Callable

import numpy as np

from gesturefsm.hand.frame import Frame
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.machine.behaviour import ESTOP, START, Behaviour
from gesturefsm.machine.callbacks import ACTIONS
from gesturefsm.machine.context import Context
from gesturefsm.machine.safety import Debouncer, speed_limited
from gesturefsm.machine.triggers import event_triggers, offset_gestures, parse_trigger, robot_trigger
from gesturefsm.recognize.factory import recognizer_for
from gesturefsm.recognize.recognizer import Recognizer
from gesturefsm.recognize.events import NO_HAND, GestureEvent
from gesturefsm.robot.controller import Controller
from gesturefsm.robot.robot import Robot, as_robot, open_robot
from gesturefsm.robot.scene import Scene


@dataclass
class Playback:
    """Where a path stands: asked for by the machine, and reached by the tool."""

    path: str
    requested: float  # arc length the machine asks for, m
    length: float
    playing: bool
    scrubbing: bool
    curve: object = field(repr=False, default=None)  # the machine.paths.Path itself
    tool: np.ndarray | None = field(repr=False, default=None)  # the tool's position this tick

    @property
    def reached(self) -> float:
        """Where the tool is along the path, m: projected only when an observer asks (not every tick)."""
        return self.curve.project(self.tool)


@dataclass
class Tick:
    """What one control tick saw and did (for observers)."""

    t: float
    state: str
    events: list[GestureEvent]
    triggers: list[str]
    tops: dict[str, str]
    target: np.ndarray
    tool: np.ndarray
    q: np.ndarray
    status: str
    safety: dict
    notes: list = field(default_factory=list)
    stage_ms: dict = field(default_factory=dict)  # hand, recognition, machine, motion (IK + the arm), per tick
    active: dict = field(default_factory=dict)  # side -> {gesture: on} of the last recognition
    probabilities: dict = field(default_factory=dict)  # side -> {class: p} (learned recognizers)
    hand: dict = field(default_factory=dict)  # side -> the latest processed frame's values (a hand seen)
    ik_ms: float = 0.0  # the last IK solve's time
    manipulability: float = float("nan")  # at the last IK solution (near 0: near a singularity)
    playback: Playback | None = None  # the behaviour's current path, when it has paths
    held: str | None = None  # what the tool holds
    selected: dict = field(default_factory=dict)  # side -> the gesture it shows now (its last frame)
    joints: np.ndarray | None = None  # the joints the robot reached (rad); ``q`` is what was commanded
    objects: dict = field(default_factory=dict)  # box name -> its position (m), where the robot observes it
    hands: dict = field(default_factory=dict)  # side -> the latest processed frame's Hand (landmarks, palm)
    workspace: str = ""  # the active workspace's name
    camera: Frame | None = None  # the tick's last camera frame (its image and pixels), if one came


class Engine:
    """One behaviour driving one robot: :meth:`step` per control tick, commands between ticks."""

    def __init__(
        self,
        behaviour: Behaviour,
        scene: Scene,
        robot: Robot | None = None,
        recognizer: Recognizer | None = None,
        gui: bool = False,
    ):
        self.behaviour = behaviour
        self.scene = scene
        # any backend's arm and task world (a Simulation made in code is both)
        self.robot = as_robot(robot) if robot is not None else open_robot(scene.robot, scene, gui)
        self.arm, self.world = self.robot.arm, self.robot.world
        s = behaviour.settings
        self.controller = Controller(self.arm, max_tool_speed=s["max_speed"])
        self.settings = s
        self.hand = HandPipeline()
        self.recognizer = recognizer or recognizer_for(behaviour.gestures)
        self.ctx = Context(self.arm, self.world, self.controller, scene.mapping, behaviour.paths, s)
        self.machine = behaviour.build(self.ctx)
        self._triggers = behaviour.triggers | {START}
        self.fire(START)
        self.debounce = Debouncer(
            s["debounce_s"],
            s["release_s"],
            offset_gestures(behaviour.triggers),
            urgent={(eg.side, eg.gesture) for eg in [behaviour.estop_gesture] if eg},
        )
        self.last_hand_t = -np.inf
        self.stale = True
        self.observers: list[Callable[[Tick], None]] = []
        self._last_status = "idle"
        self._clicks = {b.name: 0 for b in scene.buttons}
        self.safety_events: list[tuple[float, str]] = []
        self.t = 0.0
        self.tops: dict[str, str] = {"left": NO_HAND, "right": NO_HAND}
        self.active: dict[str, dict] = {}
        self.probabilities: dict[str, dict] = {}

    @property
    def state(self) -> str:
        """The machine's current state (parallel states joined by commas)."""
        st = self.ctx.state
        return ",".join(st) if isinstance(st, list) else st

    def fire(self, trigger: str) -> bool:
        """Send one trigger to the machine (triggers no transition uses are dropped here)."""
        if trigger not in self._triggers:
            return False
        return self.ctx.trigger(trigger)

    # -- commands from outside the loop (call between ticks, from the loop's thread) --------
    def estop(self) -> None:
        """Stop the arm and hold it until :meth:`reset_estop`; every trigger is held meanwhile."""
        self.ctx.estopped = True
        self.safety_events.append((self.t, "estop"))
        self.fire(ESTOP)

    def reset_estop(self) -> None:
        """Leave the e-stop, back to the behaviour's initial state."""
        self.ctx.estopped = False
        self.fire("reset")

    def press(self, trigger: str) -> bool:
        """A key standing in for a gesture or a key command (``point.hold:2``, ``key.scrub_forward``),
        in YAML spelling. Refused (False) during an e-stop, as gestures are, or when the current
        state takes no such trigger; ``ValueError`` when it does not parse."""
        name = parse_trigger(trigger).name
        if self.ctx.estopped:
            return False
        taken = name in self.machine.get_triggers(*self._leaf_states())
        self.fire(name)
        return taken

    def _leaf_states(self) -> list[str]:
        """The active states and their ancestors (a transition may leave from a parent state)."""
        st = self.ctx.state
        out: set[str] = set()
        for leaf in st if isinstance(st, list) else [st]:
            parts = leaf.split("/")
            out.update("/".join(parts[: k + 1]) for k in range(len(parts)))
        return sorted(out)

    def apply_setting(self, key: str, value) -> None:
        """Change one live setting (see :mod:`gesturefsm.machine.settings`)."""
        from gesturefsm.machine.settings import apply_setting

        apply_setting(self, key, value)

    def use_filter(self, spec) -> None:
        """Smooth hand frames with ``spec`` (a :class:`~gesturefsm.hand.filters.FilterSpec`,
        e.g. a camera source's default) from now on; before the first tick."""
        self.hand = HandPipeline(filter_factory=spec.factory())

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """The arm's (lower, upper) joint limits, rad."""
        return self.controller.limits.lower, self.controller.limits.upper

    @property
    def wall_clock(self) -> bool:
        """True when the robot runs on the wall clock (a real arm): a loop driving it must be paced."""
        return bool(self.arm.realtime)

    def renderer(self):
        """What draws the robot's scene from a camera in a process of its own (the robot's
        :attr:`~gesturefsm.robot.robot.Robot.renderer`), or None where the backend cannot draw
        its scene (a real arm)."""
        make = self.robot.renderer
        return make() if make is not None else None

    # -- one tick ----------------------------------------------------------------------
    def step(self, t: float, frames: list[Frame]) -> Tick:
        """Advance to time ``t`` with the frames that arrived since the last tick."""
        self.t = t
        ctx = self.ctx
        events: list[GestureEvent] = []
        tops: dict[str, str] = {}
        clock = time.perf_counter
        t_hand = t_rec = 0.0
        image = None
        for frame in frames:
            if frame.image is not None:
                image = frame
            c0 = clock()
            hs = self.hand.step(frame)
            c1 = clock()
            t_hand += c1 - c0
            if hs is None:
                continue
            recs = self.recognizer.update(
                frame.timestamp, hs.processed, self.hand.memory, independent=frame.independent
            )
            t_rec += clock() - c1
            for side, r in recs.items():
                events += r.events
                tops[side] = self.tops[side] = r.top
                self.active[side] = dict(zip(r.names, r.active.tolist()))
                if r.probabilities is not None:
                    self.probabilities[side] = dict(zip(r.names, r.probabilities.tolist()))
                if side == "right":
                    ctx.values = r.values
            ctx.hand = hs.processed
            if "right" in hs.processed:
                self.last_hand_t = frame.timestamp
        # stale or lost hand: hold, and re-anchor when it is back
        stale = t - self.last_hand_t > self.settings["stale_s"]
        if stale and not self.stale:
            self.safety_events.append((t, "hand_stale"))
            ctx.target = self.controller.hold()
        if stale:
            ctx.motion.reanchor()
            ctx.hand = {}
        self.stale = stale
        released = self.debounce(events, tops, t)
        triggers = ctx.robot_events + [tr for e in released for tr in event_triggers(e)]
        ctx.robot_events = []
        eg = self.behaviour.estop_gesture
        if eg and any(e.kind == "onset" and e.side == eg.side and e.gesture == eg.gesture for e in released):
            self.estop()
        self._robot_state(t)
        c2 = clock()
        for tr in triggers:
            if not ctx.estopped:
                self.fire(tr)
        c3 = clock()
        self._move(t)
        c4 = clock()
        st = self.controller.status.status
        if st != self._last_status and st in ("reached", "unreachable", "blocked"):
            ctx.robot_events.append(robot_trigger(st))
        self._last_status = st
        for name in self._clicks:
            c = self.world.clicks(name)
            if c > self._clicks[name]:
                self._clicks[name] = c
                ctx.robot_events.append(robot_trigger("clicked"))
                ctx.note("robot", f"clicked {name}")
        tool = self.arm.tool_pose()[0]
        ik = self.controller.status.ik
        tick = Tick(
            t=t,
            state=self.state,
            events=released,
            triggers=triggers,
            tops=tops,
            target=ctx.target.copy(),
            tool=tool,
            q=self.controller.q_cmd.copy(),
            status=st,
            safety={"stale": stale, "estop": ctx.estopped},
            notes=ctx.notes,
            stage_ms={
                "hand": t_hand * 1e3,
                "recognition": t_rec * 1e3,
                "machine": (c3 - c2) * 1e3,
                "motion": (c4 - c3) * 1e3,
            },
            active={k: dict(v) for k, v in self.active.items()},
            probabilities={k: dict(v) for k, v in self.probabilities.items()},
            hand={s: pf.values for s, pf in ctx.hand.items()},
            ik_ms=ik.ms if ik else 0.0,
            manipulability=ik.manipulability if ik else float("nan"),
            playback=self._playback(tool),
            held=self.world.hold,
            selected=dict(self.tops),
            joints=self.arm.q(),
            objects={b.name: self.world.box_position(b.name) for b in self.scene.boxes if self.world.observes(b.name)},
            hands={s: pf.hand for s, pf in ctx.hand.items() if pf.hand is not None},
            workspace=ctx.mapping.workspace,
            camera=image,
        )
        ctx.notes = []
        for obs in self.observers:
            obs(tick)
        return tick

    def _playback(self, tool: np.ndarray) -> Playback | None:
        ctx, m = self.ctx, self.ctx.motion
        name = m.path or next(iter(ctx.paths), None)
        if name is None:
            return None
        path = ctx.paths[name]
        return Playback(name, m.path_s, path.length, m.playing, m.scrubbing, path, tool)

    def _robot_state(self, t: float) -> None:
        """The robot's own events become robot.* triggers; the robot is told when not to be
        commanded; after a pause or a gap in its state the command restarts where it is."""
        ctx, robot = self.ctx, self.arm
        for ev in robot.events():
            name = ev.split(":", 1)[0]  # "fault: <what was wrong>" carries its detail
            ctx.robot_events.append(robot_trigger(name))
            ctx.note("robot", f"joint state {ev}")
            self.safety_events.append((t, f"robot_{ev}"))
        if robot.take_resync():
            self.controller.reset()
            ctx.target = robot.tool_pose()[0].copy()
            ctx.motion.reanchor()
        robot.pause("e-stop" if ctx.estopped else "hand lost" if self.stale else None)

    # -- motion -------------------------------------------------------------------------
    def _move(self, t: float) -> None:
        ctx = self.ctx
        dt = self.arm.period
        desired = ctx.target
        frozen = ctx.estopped or self.stale or self.arm.stale
        if not frozen:
            desired = self._desired(t, dt)
        ws = ctx.mapping.active
        self.controller.workspace = ws  # the controller keeps the box and the speed on what it commands
        desired = ws.clamp(desired)
        speed = min(ctx.params.get("speed", self.settings["max_speed"]), self.settings["max_speed"])
        # clamped again: after a workspace switch the old target may lie outside the new box
        ctx.target = ws.clamp(speed_limited(ctx.target, desired, speed * dt))
        if not frozen:
            pf = ctx.hand.get("right")
            quat = ctx.mapping.orientation(
                None if pf is None else np.array([pf["direction.x"], pf["direction.y"], pf["direction.z"]]),
                None if pf is None else np.array([pf["normal.x"], pf["normal.y"], pf["normal.z"]]),
            )
            self.controller.set_goal(ctx.target, quat)
        self.controller.tick()

    def _desired(self, t: float, dt: float) -> np.ndarray:
        """Where the tool should go now: the first motion source in :data:`MOTION_SOURCES` that
        has a goal, else the current target (hold still)."""
        for source in MOTION_SOURCES:
            goal = source(self, dt)
            if goal is not None:
                return goal
        return self.ctx.target

    def _press_goal(self, dt: float) -> np.ndarray | None:
        """A button press: each waypoint in turn until the tool (or a blocked target) is there."""
        ctx, m = self.ctx, self.ctx.motion
        if not m.press:
            return None
        goal = m.press[0]
        tool = self.arm.tool_pose()[0]
        if np.linalg.norm(tool - goal) < 0.004 or (
            np.linalg.norm(ctx.target - goal) < 1e-6 and self.controller.status.status in ("reached", "blocked")
        ):
            m.press.pop(0)
            if not m.press:
                m.reanchor()
                if self.arm.model.tool == "gripper" and self.world.hold is None:
                    self.arm.set_tool(False)  # the fingers closed to press open again
        return goal

    def _step_goal(self, dt: float) -> np.ndarray | None:
        """One step of a stepped motion, until the target reaches it."""
        ctx, m = self.ctx, self.ctx.motion
        if m.step_goal is None:
            return None
        if np.linalg.norm(ctx.target - m.step_goal) < 1e-6:
            m.step_goal = None
            m.reanchor()
            return None
        return m.step_goal

    def _path_goal(self, dt: float) -> np.ndarray | None:
        """On the current path: scrubbed by the hand, played at the path's speed (its actions run
        as they are passed), or held where it is while the hand does not follow."""
        ctx, m = self.ctx, self.ctx.motion
        path = ctx.paths.get(m.path) if m.path else None
        if path is None:
            return None
        if m.scrubbing:
            p = ctx.hand_point(m.scrub_anchor[2])
            if p is not None:
                x0, s0, _ = m.scrub_anchor
                m.path_s = float(np.clip(s0 + (p[0] - x0) * path.length / 0.15, 0, path.length))
            return path.at(m.path_s)
        if m.playing:
            s0 = m.path_s
            m.path_s = min(path.length, m.path_s + path.speed * dt)
            for name in path.actions_between(s0, m.path_s):
                ACTIONS.get(name).fn(ctx)
            if m.path_s >= path.length:
                m.playing = False
                ctx.robot_events.append(robot_trigger("reached"))
            return path.at(m.path_s)
        return None if m.follow else path.at(m.path_s)

    def _follow_goal(self, dt: float) -> np.ndarray | None:
        """The hand followed from its anchor, through the mapping (along one axis when strict)."""
        ctx, m = self.ctx, self.ctx.motion
        if not m.follow:
            return None
        clutch = self.behaviour.clutch
        hand = ctx.hand_point()
        # a release not yet certain (safety.Debouncer): hold still, so a box let go is let go where it was
        if (
            hand is None
            or (clutch is not None and self.tops.get(clutch.side) != clutch.gesture)
            or self.debounce.releasing
        ):
            m.reanchor()
            return ctx.target
        if m.anchor_hand is None:
            m.anchor_hand, m.anchor_tool = hand, ctx.target.copy()
        d = ctx.mapping.displacement(hand - m.anchor_hand)
        goal = m.anchor_tool + d
        if m.strict_axis is not None:
            a = m.strict_axis
            along = float(np.clip(goal @ a, *m.strict_range))
            goal = m.anchor_tool + a * (along - m.anchor_tool @ a)
        return goal

    def close(self) -> None:
        """Close the robot."""
        self.robot.close()


# the motion sources, first with a goal wins: a press, a step, a path, then the hand followed
MOTION_SOURCES: tuple[Callable[[Engine, float], np.ndarray | None], ...] = (
    Engine._press_goal,
    Engine._step_goal,
    Engine._path_goal,
    Engine._follow_goal,
)
