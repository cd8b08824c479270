"""Success and failure criteria of scenarios: one registered class per kind.

A scenario lists criteria as ``- box_in_goal: box_a`` or ``- no_collision``. Each
kind parses its own YAML value (checking names against the scene and the
behaviour, so a typo is a ``file:line`` error before anything runs) and judges a
run from the engine and a :class:`Watch` of what happened during it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gesturefsm.machine.behaviour import Behaviour
from gesturefsm.machine.engine import Engine, Tick
from gesturefsm.registry import Registry, did_you_mean
from gesturefsm.robot.world import cannot_check
from gesturefsm.robot.scene import Box, Button, Drawer, Scene
from gesturefsm.yamlio import Doc, short


@dataclass
class Outcome:
    """One criterion judged: did it hold, and why."""

    criterion: str
    ok: bool
    why: str
    checked: bool = True  # False: this robot backend cannot observe what it needs (ok is False then)

    def as_dict(self) -> dict:
        """The outcome as a JSON-ready dict (``checked`` only when it could not be checked)."""
        d = {"criterion": self.criterion, "ok": self.ok, "why": self.why}
        return d if self.checked else {**d, "checked": False}


DONE_FOR_S = 1.0  # the operator done this long (s of the run's time): the run is over, the criteria judged


@dataclass
class Finish:
    """When a scenario's run is over, the one rule the headless runner and the dashboard share: the
    operator done for :data:`DONE_FOR_S` of the run's time (``"script done"``), or the time limit
    reached (``"time limit"``). Call :meth:`over` once a tick."""

    period: float  # s a tick
    time_limit: float | None = None
    done_for: float = 0.0

    def over(self, t: float, operator_done: bool) -> str | None:
        """Why the run is over at time ``t`` (s), or None while it goes on."""
        self.done_for = self.done_for + self.period if operator_done else 0.0
        if self.done_for >= DONE_FOR_S:
            return "script done"
        if self.time_limit is not None and t + 1e-9 >= self.time_limit:
            return "time limit"
        return None


class Watch:
    """What criteria need over a whole run (socket history, collisions, gestures), from every tick."""

    def __init__(self, engine: Engine):
        self.engine = engine
        self.max_opening: dict[tuple, float] = {}
        self.closed_after_open: dict[tuple, bool] = {}
        self.collisions: list[tuple[float, str]] = []
        self.contacts_seen = False  # the robot reported contacts at least once (a real arm may never)
        self.gestures: dict[str, int] = {}

    def __call__(self, tick: Tick) -> None:
        world = self.engine.world
        for d in world.scene.drawers:
            for k in range(d.sockets):
                o = world.socket_opening(d.name, k)
                key = (d.name, k)
                self.max_opening[key] = max(self.max_opening.get(key, 0.0), o)
                if self.max_opening[key] > 0.05 and o < 0.02:
                    self.closed_after_open[key] = True
        contacts = world.contacts()
        self.contacts_seen = self.contacts_seen or contacts is not None
        for a, b in contacts or ():
            if not self.collisions or self.collisions[-1][1] != f"{a}-{b}":
                self.collisions.append((round(tick.t, 2), f"{a}-{b}"))
        for e in tick.events:
            if e.kind == "onset" and e.gesture not in ("none", "unknown", "no_hand"):
                self.gestures[e.gesture] = self.gestures.get(e.gesture, 0) + 1


class Kind:
    """A kind of criterion. ``parse`` checks the YAML value and returns the arguments;
    ``judge`` decides from them; ``needs`` names what the robot must observe."""

    name = ""

    def parse(self, value, d: Doc, scene: Scene, behaviour: Behaviour, what: str) -> dict:
        """The arguments of the YAML ``value``; the base kind takes only ``true`` (else a ConfigError)."""
        if value is not True:
            raise d.error(f"{what}: {self.name} takes true, got {short(value)}")
        return {}

    def relies_on(self, args: dict) -> str | None:
        """What of the world this criterion is judged from: its object (None: nothing reported)."""
        return args.get("box") or args.get("drawer") or args.get("button")

    def needs(self, args: dict, watch: Watch) -> str | None:
        """What this criterion needs that the robot does not observe, or None."""
        name = args.get("box") or args.get("drawer") or args.get("button")
        if name is not None and not watch.engine.world.observes(name):
            return f"{name}'s state"
        return None

    def judge(self, args: dict, engine: Engine, watch: Watch, t: float) -> tuple[bool, str]:
        """(held, why) at ``t`` (s) of the run, from the arguments, the engine and what the watch saw."""
        raise NotImplementedError


KINDS: Registry[Kind] = Registry("criterion")


def kind(cls: type[Kind]) -> type[Kind]:
    """Register a criterion kind under its ``name``."""
    KINDS.register(cls.name, cls())
    return cls


@dataclass
class Criterion:
    """One criterion of a scenario, as parsed: its kind, its arguments, its line."""

    kind: str
    args: dict
    line: int | None

    @property
    def text(self) -> str:
        """The criterion as text: its kind, with its arguments in brackets when it has any."""
        if not self.args:
            return self.kind
        return f"{self.kind}(" + ", ".join(f"{k}={v}" for k, v in self.args.items()) + ")"

    def evaluate(self, engine: Engine, watch: Watch, t: float) -> Outcome:
        """Judge this criterion now, ``t`` seconds into the run. An object whose reported state
        contradicted itself (a stranger's pose, a jump) is never judged: it cannot be believed."""
        k = KINDS.get(self.kind)
        name = k.relies_on(self.args)
        why = engine.world.contradicted(name) if name is not None else None
        if why is not None:
            return Outcome(
                self.text,
                False,
                f"cannot be believed: {name}'s reported state contradicted itself ({why})",
                checked=False,
            )
        missing = k.needs(self.args, watch)
        if missing is not None:
            return Outcome(self.text, False, cannot_check(engine.world, missing), checked=False)
        ok, why = k.judge(self.args, engine, watch, t)
        return Outcome(self.text, bool(ok), why)


def parse_criterion(item, file: str, line, scene: Scene, behaviour: Behaviour, what: str) -> Criterion:
    """One YAML entry (``name`` or ``{name: value}``) -> a checked :class:`Criterion`."""
    if isinstance(item, str):
        item = {item: True}
    d = Doc(item, file, what, line)
    keys = d.keys()
    if len(keys) != 1 or keys[0] not in KINDS:
        got = ", ".join(k if isinstance(k, str) and k.isprintable() else short(k) for k in keys) or "nothing"
        hint = did_you_mean(keys[0], KINDS) if len(keys) == 1 else ""
        raise d.error(f"{what}: one of {', '.join(KINDS)} per entry, got {got}{hint}")
    name = keys[0]
    return Criterion(name, KINDS.get(name).parse(d.get(name), d, scene, behaviour, what), d.line)


# -- the kinds ----------------------------------------------------------------------


@kind
class BoxInGoal(Kind):
    """``box_in_goal: BOX``: the box rests in its goal region, let go of."""

    name = "box_in_goal"

    def parse(self, value, d, scene, behaviour, what):
        """``{box: NAME}`` for the name of a box with a goal in the scene; else a :class:`ConfigError`."""
        obj = scene.objects().get(value) if isinstance(value, str) else None
        if not isinstance(obj, Box) or obj.goal is None:
            raise d.error(f"{what}: box_in_goal {short(value)} is not a box with a goal in {scene.path}")
        return {"box": value}

    def judge(self, args, engine, watch, t):
        """Held when the box lies in its goal region and the tool no longer holds anything."""
        world = engine.world
        box = next(b for b in world.scene.boxes if b.name == args["box"])
        p = world.box_position(box.name)
        why = (
            f"box at {np.round(p, 3).tolist()}, goal {np.round(box.goal.center, 3).tolist()} "
            f"± {np.round(box.goal.size / 2, 3).tolist()}" + ("; still held" if world.hold else "")
        )
        return box.goal.contains(p) and world.hold is None, why


class _Socket(Kind):
    limit = ""

    def parse(self, value, d, scene, behaviour, what):
        sd = Doc(value, d.file, f"{what}.{self.name}", d.line)
        sd.check_keys(["drawer", "socket", "min", "max"])
        dr = sd.string("drawer", required=True)
        objs = scene.objects()
        if not isinstance(objs.get(dr), Drawer):
            raise sd.error(f"{sd.what}: {dr!r} is not a drawer of {scene.path}")
        k = sd.number("socket", 0, min=0, max=objs[dr].sockets - 1)
        args = {"drawer": dr, "socket": int(k)}
        k = scene.scale  # lengths as the file says them, for the scene as fitted to its arm
        if self.limit == "min":
            args["min"] = round(sd.number("min", 0.15, min=0.0, max=objs[dr].travel / k) * k, 4)
        else:
            args["max"] = round(sd.number("max", 0.02, min=0.0) * k, 4)
        return args


@kind
class SocketOpened(_Socket):
    """``socket_opened: {drawer: D, socket: K, min: M}``: the drawer was pulled at least M out."""

    name, limit = "socket_opened", "min"

    def judge(self, args, engine, watch, t):
        """Held when the socket was opened at least ``min`` (m) at some point of the run."""
        m = watch.max_opening.get((args["drawer"], args["socket"]), 0.0)
        return m >= args["min"] - 1e-3, f"opened to {m:.3f} m at most (needed {args['min']} m)"


@kind
class SocketClosed(_Socket):
    """``socket_closed: {drawer: D, socket: K, max: M}``: opened, then closed again to within M."""

    name, limit = "socket_closed", "max"

    def judge(self, args, engine, watch, t):
        """Held when the socket was closed again after opening and is open at most ``max`` (m) now."""
        key = (args["drawer"], args["socket"])
        now = engine.world.socket_opening(*key)
        was = watch.closed_after_open.get(key, False)
        return was and now <= args[
            "max"
        ], f"now open {now:.3f} m; {'was' if was else 'never'} closed again after opening"


@kind
class Clicks(Kind):
    """``clicks: {button: B, count: N}``: the button was clicked exactly N times."""

    name = "clicks"

    def parse(self, value, d, scene, behaviour, what):
        """``{button: NAME, count: N}`` for a button of the scene (count 1 by default)."""
        sd = Doc(value, d.file, f"{what}.clicks", d.line)
        sd.check_keys(["button", "count"])
        b = sd.string("button", required=True)
        if not isinstance(scene.objects().get(b), Button):
            raise sd.error(f"{sd.what}: {b!r} is not a button of {scene.path}")
        return {"button": b, "count": int(sd.number("count", 1, min=0))}

    def judge(self, args, engine, watch, t):
        """Held when the button was clicked exactly ``count`` times."""
        n = engine.world.clicks(args["button"])
        return n == args["count"], f"clicked {n} time(s), wanted {args['count']}"


@kind
class NoCollision(Kind):
    """``no_collision``: the arm touched nothing but what it was meant to."""

    name = "no_collision"

    def relies_on(self, args):
        """The contacts the robot reports."""
        return "contacts"

    def needs(self, args, watch):
        """``contact`` when the robot never reported contacts, else None."""
        return None if watch.contacts_seen else "contact"

    def judge(self, args, engine, watch, t):
        """Held when no robot link touched anything it should not during the run."""
        return not watch.collisions, "no contact" if not watch.collisions else f"contacts: {watch.collisions[:5]}"


@kind
class NoSafetyStop(Kind):
    """``no_safety_stop``: nothing e-stopped the arm."""

    name = "no_safety_stop"

    def judge(self, args, engine, watch, t):
        """Held when no e-stop happened during the run."""
        stops = [e for e in engine.safety_events if e[1] == "estop"]
        return not stops, "none" if not stops else f"e-stops at {[s[0] for s in stops]}"


@kind
class State(Kind):
    """``state: NAME``: the machine is in that state (or inside it) at the end."""

    name = "state"

    def parse(self, value, d, scene, behaviour, what):
        """``{state: NAME}`` for a state of the behaviour; else a :class:`ConfigError`."""
        if value not in behaviour.all_states:
            raise d.error(f"{what}: state {value!r} is not a state of {behaviour.path}")
        return {"state": value}

    def judge(self, args, engine, watch, t):
        """Held when the machine is in the state (or one of its children)."""
        st = engine.state
        return st == args["state"] or st.startswith(args["state"] + "/"), f"the machine is in {st}"


@kind
class Within(Kind):
    """``within: SECONDS``: the task was done within that time."""

    name = "within"

    def parse(self, value, d, scene, behaviour, what):
        """``{seconds: S}`` from the ``within`` field (at least 0.1 s)."""
        return {"seconds": d.number("within", required=True, min=0.1)}

    def judge(self, args, engine, watch, t):
        """Held when ``t`` is at most the time allowed (s)."""
        return t <= args["seconds"], f"took {t:.1f} s (limit {args['seconds']} s)"
