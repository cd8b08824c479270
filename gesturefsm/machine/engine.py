"""The live loop: frames in, robot motion out, one control tick at a time.

source -> hand pipeline -> recognizer -> debounce / safety -> machine -> motion
-> controller -> simulation, with the robot's events fed back to the machine.
Observers (logs, the dashboard) get a :class:`Tick` after each step and never
reach into the loop.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from gesturefsm.hand.frame import Frame
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.machine.behaviour import ESTOP, START, Behaviour
from gesturefsm.machine.callbacks import ACTIONS
from gesturefsm.machine.context import Context
from gesturefsm.machine.safety import Debouncer, speed_limited
from gesturefsm.machine.triggers import event_triggers, offset_gestures, sided
from gesturefsm.recognize.deterministic import DeterministicRecognizer
from gesturefsm.recognize.events import NO_HAND, GestureEvent
from gesturefsm.robot.controller import Controller
from gesturefsm.robot.interface import Robot, open_robot
from gesturefsm.robot.scene import Scene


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
    stage_ms: dict = field(default_factory=dict)   # hand, recognition, machine, motion (IK + sim), per tick
    active: dict = field(default_factory=dict)     # side -> {gesture: on} of the last recognition
    probabilities: dict = field(default_factory=dict)   # side -> {class: p} (learned recognizers)


class Engine:
    def __init__(self, behaviour: Behaviour, scene: Scene, sim: Robot | None = None,
                 recognizer=None, gui: bool = False):
        self.behaviour = behaviour
        self.scene = scene
        self.sim = sim or open_robot(scene.robot, scene, gui)   # the robot: any backend (named sim for history)
        s = behaviour.settings
        self.controller = Controller(self.sim, max_tool_speed=s["max_speed"])
        self.settings = s
        self.hand = HandPipeline()
        self.recognizer = recognizer or DeterministicRecognizer(behaviour.gestures)
        self.ctx = Context(self.sim, self.controller, scene.mapping, behaviour.paths, s)
        self.machine = behaviour.build(self.ctx)
        self._triggers = behaviour.triggers | {START}
        self.fire(START)
        self.debounce = Debouncer(s["debounce_s"], s["release_s"], offset_gestures(behaviour.triggers),
                                  urgent=sided(s.get("estop_gesture")))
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
        st = self.ctx.state
        return ",".join(st) if isinstance(st, list) else st

    def fire(self, trigger: str) -> bool:
        """Send one trigger to the machine (triggers no transition uses are dropped here)."""
        if trigger not in self._triggers:
            return False
        return self.ctx.trigger(trigger)

    def estop(self) -> None:
        self.ctx.estopped = True
        self.safety_events.append((self.t, "estop"))
        self.fire(ESTOP)

    def reset_estop(self) -> None:
        self.ctx.estopped = False
        self.fire("reset")

    # -- one tick ----------------------------------------------------------------------
    def step(self, t: float, frames: list[Frame]) -> Tick:
        """Advance to time ``t`` with the frames that arrived since the last tick."""
        self.t = t
        ctx = self.ctx
        events: list[GestureEvent] = []
        tops: dict[str, str] = {}
        clock = time.perf_counter
        t_hand = t_rec = 0.0
        for frame in frames:
            c0 = clock()
            hs = self.hand.step(frame)
            c1 = clock()
            t_hand += c1 - c0
            if hs is None:
                continue
            recs = self.recognizer.update(frame.timestamp, hs.processed, self.hand.memory,
                                          independent=frame.independent)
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
        eg = self.settings.get("estop_gesture")
        if eg and any(e.kind == "onset" and f"{e.side}:{e.gesture}".endswith(eg) for e in released):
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
            ctx.robot_events.append(f"robot__{st}")
        self._last_status = st
        for name in self._clicks:
            c = self.sim.clicks(name)
            if c > self._clicks[name]:
                self._clicks[name] = c
                ctx.robot_events.append("robot__clicked")
                ctx.note("robot", f"clicked {name}")
        tool = self.sim.tool_pose()[0]
        tick = Tick(t, self.state, released, triggers, tops, ctx.target.copy(), tool, self.controller.q_cmd.copy(),
                    st, {"stale": stale, "estop": ctx.estopped}, ctx.notes,
                    {"hand": t_hand * 1e3, "recognition": t_rec * 1e3, "machine": (c3 - c2) * 1e3,
                     "motion": (c4 - c3) * 1e3}, {k: dict(v) for k, v in self.active.items()},
                    {k: dict(v) for k, v in self.probabilities.items()})
        ctx.notes = []
        for obs in self.observers:
            obs(tick)
        return tick

    def _robot_state(self, t: float) -> None:
        """The robot's own events become robot.* triggers; the robot is told when not to be
        commanded; after a pause or a gap in its state the command restarts where it is."""
        ctx, robot = self.ctx, self.sim
        for ev in robot.events():
            ctx.robot_events.append(f"robot__{ev}")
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
        dt = self.sim.period
        desired = ctx.target
        frozen = ctx.estopped or self.stale or self.sim.stale
        if not frozen:
            desired = self._desired(t, dt)
        ws = ctx.mapping.active
        self.controller.workspace = ws   # the controller keeps the box and the speed on what it commands
        desired = ws.clamp(desired)
        speed = min(ctx.params.get("speed", self.settings["max_speed"]), self.settings["max_speed"])
        # clamped again: after a workspace switch the old target may lie outside the new box
        ctx.target = ws.clamp(speed_limited(ctx.target, desired, speed * dt))
        if not frozen:
            pf = ctx.hand.get("right")
            quat = ctx.mapping.orientation(
                None if pf is None else np.array([pf["direction.x"], pf["direction.y"], pf["direction.z"]]),
                None if pf is None else np.array([pf["normal.x"], pf["normal.y"], pf["normal.z"]]))
            self.controller.set_goal(ctx.target, quat)
        self.controller.tick()

    def _desired(self, t: float, dt: float) -> np.ndarray:
        ctx, m = self.ctx, self.ctx.motion
        tool = self.sim.tool_pose()[0]
        if m.press:
            goal = m.press[0]
            if np.linalg.norm(tool - goal) < 0.004 or (
                    np.linalg.norm(ctx.target - goal) < 1e-6 and self.controller.status.status in ("reached", "blocked")):
                m.press.pop(0)
                if not m.press:
                    m.reanchor()
            return goal
        if m.step_goal is not None:
            if np.linalg.norm(ctx.target - m.step_goal) < 1e-6:
                m.step_goal = None
                m.reanchor()
            else:
                return m.step_goal
        path = ctx.paths.get(m.path) if m.path else None
        if path is not None and m.scrubbing:
            p = ctx.hand_point(m.scrub_anchor[2])
            if p is not None:
                x0, s0, _ = m.scrub_anchor
                m.path_s = float(np.clip(s0 + (p[0] - x0) * path.length / 0.15, 0, path.length))
            return path.at(m.path_s)
        if path is not None and m.playing:
            s0 = m.path_s
            m.path_s = min(path.length, m.path_s + path.speed * dt)
            for name in path.actions_between(s0, m.path_s):
                ACTIONS.get(name).fn(ctx)
            if m.path_s >= path.length:
                m.playing = False
                ctx.robot_events.append("robot__reached")
            return path.at(m.path_s)
        if path is not None and not m.follow:
            return path.at(m.path_s)
        if m.follow:
            clutch = self.settings.get("clutch")
            hand = ctx.hand_point()
            if clutch:
                side, _, name = clutch.rpartition(":")
                clutch_ok = self.tops.get(side or "right") == name
            # a release not yet certain (safety.Debouncer): hold still, so a box let go is let go where it was
            if hand is None or (clutch and not clutch_ok) or self.debounce.releasing:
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
        return ctx.target

    def close(self) -> None:
        self.sim.close()

