"""What actions and guards act on: the robot, the mapping, the motion sources.

The :class:`Context` is the model of the transitions machine. Motion is decided
here, once per tick, from which sources are on (follow, strict axis, a step, a
button press, a path); the safety rules (hold, e-stop, clamping, speed) apply to
whatever comes out.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gesturefsm.hand.frame import DIRECTIONS
from gesturefsm.machine.callbacks import OBJECT_KINDS, Param, action, guard
from gesturefsm.machine.triggers import robot_trigger
from gesturefsm.robot.arm import Arm
from gesturefsm.robot.world import TaskWorld, object_in_zone
from gesturefsm.robot.mapping import LEAP_TO_BASE, WorkspaceMapping
from gesturefsm.robot.scene import Box, Button, Drawer
from gesturefsm.safety_limits import TOOL_SPEED

HAND_DIRECTIONS = DIRECTIONS  # step_move's directions, in the sensor's axes
# m above a button's cap a gripper closes its fingers before it presses: past its fingertips'
# reach below the tool point (the Panda's pads, 1.1 cm), and time enough for them to close
GRIPPER_PRESS_CLEAR_M = 0.04


@dataclass
class Motion:
    """Where the arm's motion comes from now: following the hand (anchors, strict axis and range in m),
    a step goal, queued presses, and path playback or scrubbing."""

    follow: bool = False
    anchor_hand: np.ndarray | None = None  # hand point (Leap) when following (re)started
    anchor_tool: np.ndarray | None = None  # commanded tool position then
    strict_axis: np.ndarray | None = None  # unit vector: follow only along it
    strict_range: tuple[float, float] = (-np.inf, np.inf)  # along the axis, base frame
    step_goal: np.ndarray | None = None
    press: list = field(default_factory=list)  # queued press targets (button clicks)
    press_button: str | None = None
    path: str | None = None
    path_s: float = 0.0
    playing: bool = False
    scrubbing: bool = False
    scrub_anchor: tuple[float, float] | None = None  # (hand x, path s) when the scrub started

    def reanchor(self) -> None:
        """Anchor afresh at the next hand point (the tool does not jump to the hand)."""
        self.anchor_hand = None


class Context:
    """The machine's model: everything an action or guard may touch. ``arm`` and ``world`` are
    the robot's (:mod:`gesturefsm.robot.arm`, :mod:`gesturefsm.robot.world`), of any backend."""

    def __init__(self, arm: Arm, world: TaskWorld, controller, mapping: WorkspaceMapping, paths: dict, settings: dict):
        self.arm, self.world = arm, world
        self.controller = controller
        self.mapping = mapping
        self.paths = paths
        self.settings = settings
        self.motion = Motion()
        self.target = arm.tool_pose()[0].copy()  # the commanded tool position
        self.params: dict[str, float] = {"speed": settings.get("max_speed", TOOL_SPEED.default)}
        self.values: dict[str, float] = {}  # latest value gestures (right hand)
        self.hand: dict[str, object] = {}  # side -> latest ProcessedFrame
        self.notes: list[tuple[str, str]] = []  # (kind, text) events for logs
        self.robot_events: list[str] = []  # robot.* triggers to fire next tick
        self.estopped = False

    def note(self, kind: str, text: str) -> None:
        """Keep an event of ``kind`` for the logs of this tick."""
        self.notes.append((kind, text))

    # -- helpers for actions --------------------------------------------------------
    def hand_point(self, side: str = "right") -> np.ndarray | None:
        """The hand point driving the tool (palm or index tip, Leap frame, m) on ``side``; None
        without a hand."""
        pf = self.hand.get(side)
        if pf is None:
            return None
        key = "tip.index" if self.mapping.point == "index" else "palm"
        return np.array([pf[f"{key}.x"], pf[f"{key}.y"], pf[f"{key}.z"]])

    def in_zone(self) -> tuple[str | None, object | None, int | None]:
        """The object whose action zone the tool is in: (name, object, socket); Nones when none."""
        return object_in_zone(self.world) or (None, None, None)


# -- actions ------------------------------------------------------------------------


@action("follow_on")
def follow_on(ctx: Context) -> None:
    """Live mapping: the tool follows the hand, relative to where both are now."""
    ctx.motion.follow = True
    ctx.motion.reanchor()


@action("follow_off", safe=True)
def follow_off(ctx: Context) -> None:
    """Stop following the hand (the arm holds)."""
    ctx.motion.follow = False


@action("hold", safe=True)
def hold(ctx: Context) -> None:
    """Stop every motion source and hold the current pose."""
    m = ctx.motion
    m.follow = m.playing = m.scrubbing = False
    m.step_goal = None
    m.press.clear()
    ctx.target = ctx.controller.hold()


@action("attach")
def attach(ctx: Context) -> None:
    """Suction on: hold the box or drawer socket in whose zone the tool is."""
    ctx.arm.set_tool(True)
    name = ctx.world.attach()
    if name:
        ctx.note("robot", f"attached {name}")
        ctx.robot_events.append(robot_trigger("attached"))


@action("detach")
def detach(ctx: Context) -> None:
    """Suction off: release what the tool holds."""
    ctx.arm.set_tool(False)
    name = ctx.world.release()
    if name:
        ctx.note("robot", f"released {name}")
        ctx.robot_events.append(robot_trigger("released"))
    strict_axis_off(ctx)


@action("strict_axis_on")
def strict_axis_on(ctx: Context) -> None:
    """Strict one-axis mode (thesis 7.1.5): follow only along the held socket's slide axis,
    within its travel."""
    hold_ = ctx.world.hold
    if not hold_ or not hold_.socket:
        return
    d = ctx.world.scene.objects()[hold_.socket[0]]
    axis = d.axis_vec
    along = float(ctx.target @ axis)
    opening = ctx.world.socket_opening(*hold_.socket)
    ctx.motion.strict_axis = axis
    ctx.motion.strict_range = (along - opening, along - opening + d.travel)
    ctx.motion.reanchor()


@action("strict_axis_off", safe=True)
def strict_axis_off(ctx: Context) -> None:
    """Leave strict one-axis mode."""
    if ctx.motion.strict_axis is not None:
        ctx.motion.strict_axis = None
        ctx.motion.strict_range = (-np.inf, np.inf)
        ctx.motion.reanchor()


@action("step_move", Param("direction", tuple(HAND_DIRECTIONS)), Param("distance", float, 0.1))
def step_move(ctx: Context, direction: str, distance: float) -> None:
    """Iterative mode (7.1.6): move the tool ``distance`` m (default 0.1) the way the hand
    swiped (left, right, up, down, forward, back, as the user sees it), through the
    active workspace's axes."""
    d = ctx.mapping.active.matrix @ (LEAP_TO_BASE @ np.array(HAND_DIRECTIONS[direction], float))
    base = ctx.motion.step_goal if ctx.motion.step_goal is not None else ctx.target
    ctx.motion.step_goal = ctx.mapping.active.clamp(base + distance * d)


@action("click")
def click(ctx: Context) -> None:
    """Press the button in whose zone the tool is: down past its travel, then back up."""
    name, obj, _ = ctx.in_zone()
    if not isinstance(obj, Button):
        return
    top = obj.action_point
    ctx.motion.press = [top - np.array([0, 0, obj.travel * 1.4]), top + np.array([0, 0, 0.03])]
    ctx.motion.press_button = name
    if ctx.arm.model.tool == "gripper" and ctx.world.hold is None:
        # a gripper presses with its fingers closed: open, the cap fits between them, and fingers
        # closing on the way down grip the cap's sides. So it rises clear of the cap first.
        ctx.arm.set_tool(True)
        ctx.motion.press.insert(0, top + np.array([0, 0, GRIPPER_PRESS_CLEAR_M]))
    ctx.note("robot", f"clicking {name}")


@action("play", Param("path", str, ""))
def play(ctx: Context, path: str) -> None:
    """Play a path (the first of the behaviour when not named) from where it stands."""
    m = ctx.motion
    m.path = path or m.path or next(iter(ctx.paths), None)
    m.playing = m.path is not None


@action("stop", safe=True)
def stop(ctx: Context) -> None:
    """Stop path playback where it is."""
    ctx.motion.playing = False


@action("rewind")
def rewind(ctx: Context) -> None:
    """Back to the start of the path (the tool moves there at the speed limit)."""
    ctx.motion.path_s = 0.0
    ctx.motion.playing = False


@action("scrub_on", Param("side", ("left", "right"), "left"))
def scrub_on(ctx: Context, side: str) -> None:
    """Grab-to-scrub (7.1.4): the hand's sideways motion moves along the path."""
    p = ctx.hand_point(side)
    m = ctx.motion
    m.path = m.path or next(iter(ctx.paths), None)
    if p is None or m.path is None:
        return
    m.playing = False
    m.scrubbing = True
    m.scrub_anchor = (float(p[0]), m.path_s, side)


@action("scrub_step", Param("fraction", float))
def scrub_step(ctx: Context, fraction: float) -> None:
    """Move the path position by ``fraction`` of the path's length (a scrub key; negative: back).
    The tool goes there at the speed limit; the path does not play."""
    m = ctx.motion
    m.path = m.path or next(iter(ctx.paths), None)
    if m.path is None:
        return
    length = ctx.paths[m.path].length
    m.path_s = float(np.clip(m.path_s + fraction * length, 0.0, length))


@action("scrub_off", safe=True)
def scrub_off(ctx: Context) -> None:
    """Stop scrubbing."""
    ctx.motion.scrubbing = False


@action("switch_workspace", Param("name", str))
def switch_workspace(ctx: Context, name: str) -> None:
    """Map the hand into another workspace (above, wall, table, or the scene's own)."""
    ctx.mapping = ctx.mapping.with_(workspace=name)
    ctx.motion.reanchor()


@action("toggle_fixed_orientation")
def toggle_fixed_orientation(ctx: Context) -> None:
    """Switch between the workspace's fixed tool orientation and the live palm orientation."""
    ctx.mapping = ctx.mapping.with_(fixed_orientation=not ctx.mapping.fixed_orientation)


@action("set_scale", Param("scale", float))
def set_scale(ctx: Context, scale: float) -> None:
    """Hand-to-robot scale factor (smaller = finer)."""
    ctx.mapping = ctx.mapping.with_(scale=float(np.clip(scale, 0.05, 10.0)))
    ctx.motion.reanchor()


@action(
    "set_from_value",
    Param("value", str),
    Param("param", ("scale", "speed")),
    Param("low", float, 0.0),
    Param("high", float, 1.0),
)
def set_from_value(ctx: Context, value: str, param: str, low: float, high: float) -> None:
    """Set ``scale`` or ``speed`` from a value gesture (0..1 -> low..high), e.g. pinch distance."""
    v = ctx.values.get(value)
    if v is None or v != v:
        return
    x = low + v * (high - low)
    if param == "scale":
        set_scale(ctx, x)
    else:
        ctx.params["speed"] = float(np.clip(x, 0.0, ctx.settings.get("max_speed", TOOL_SPEED.default)))


@action("log", Param("message", str, ""), safe=True)
def log(ctx: Context, message: str) -> None:
    """Write a note to the run log."""
    ctx.note("log", message)


# -- guards -----------------------------------------------------------------------


@guard("near", Param("kind", OBJECT_KINDS, "any"))
def near(ctx: Context, kind: str) -> bool:
    """The tool is within the action zone of an object (of a kind)."""
    _, obj, _ = ctx.in_zone()
    kinds = {"box": Box, "drawer": Drawer, "button": Button}
    return obj is not None and (kind == "any" or isinstance(obj, kinds[kind]))


@guard("holding")
def holding(ctx: Context) -> bool:
    """The suction tool holds something."""
    return ctx.world.hold is not None


@guard("in_workspace")
def in_workspace(ctx: Context) -> bool:
    """The tool is inside the active workspace box."""
    return ctx.mapping.active.contains(ctx.arm.tool_pose()[0], margin=0.01)


@guard("robot", Param("status", ("idle", "moving", "reached", "unreachable", "blocked")))
def robot(ctx: Context, status: str) -> bool:
    """The controller's last status."""
    return ctx.controller.status.status == status


@guard("confidence", Param("minimum", float))
def confidence(ctx: Context, minimum: float) -> bool:
    """The right hand's tracking confidence is at least ``minimum``."""
    pf = ctx.hand.get("right")
    return pf is not None and pf["confidence"] >= minimum
