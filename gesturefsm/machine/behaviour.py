"""Behaviour files (``behaviours/*.yaml``) checked and compiled into a HierarchicalMachine.

YAML -> plain dicts (states with ``name``, ``children``, ``initial``, ``parallel``;
transitions with ``trigger``, ``source``, ``dest``, ``guard``, ``actions``) -> one
loader that resolves every name against its registry (gestures, actions, guards,
scene objects, paths) and reports mistakes at their line -> the same dicts feed
transitions' machine and its diagrams. State paths use ``/``: ``interactive/holding``.

Built in, in every machine: an ``estop`` state reachable from every state by the
``estop`` trigger, and ``reset`` back to the initial state from it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

from transitions.extensions import HierarchicalGraphMachine, HierarchicalMachine
from transitions.extensions.nesting import NestedState

from gesturefsm import shipped
from gesturefsm.errors import ConfigError, content_errors
from gesturefsm.machine import context as _context  # noqa: F401  (registers the actions and guards)
from gesturefsm.machine.callbacks import ACTIONS, GUARDS, Call, parse_call
from gesturefsm.machine.paths import parse_paths
from gesturefsm.machine.triggers import SPECIAL_GESTURES, Trigger, hand_gesture, parse_trigger
from gesturefsm.recognize.rules.gestureset import GestureSet, load_gestures
from gesturefsm.robot.mapping import WorkspaceMapping
from gesturefsm.robot.scene import Scene
from gesturefsm.yamlio import LINE, Collector, Doc, load_yaml, short
from gesturefsm.registry import did_you_mean
from gesturefsm.safety_limits import BEHAVIOUR as BEHAVIOUR_LIMITS, read_limits

# transitions logs a warning for every trigger the current state does not take; a live
# loop sends many such (robot.reached, hold marks) on purpose, so only its errors show
logging.getLogger("transitions").setLevel(logging.ERROR)

VERSION = 1
SEP = "/"
ESTOP = "estop"
BOOT, START = "boot", "start"
DEFAULT_SETTINGS = {
    **{k: lim.default for k, lim in BEHAVIOUR_LIMITS.items()},
    "clutch": None,
    "estop_gesture": None,
}


class _State(NestedState):
    separator = SEP


class _Machine(HierarchicalMachine):
    state_cls = _State


_GraphState = type("_GraphState", (HierarchicalGraphMachine.state_cls,), {"separator": SEP})


class _GraphMachine(HierarchicalGraphMachine):
    state_cls = _GraphState


@dataclass
class TransitionSpec:
    """One transition of a behaviour file: its trigger, source states, destination (None: internal),
    guards, actions and line."""

    trigger: Trigger
    source: list[str]
    dest: str | None
    guards: list[Call]
    actions: list[Call]
    line: int | None


@dataclass
class StateSpec:
    """One state of a behaviour file: its full path, children, initial child, whether parallel,
    enter and exit actions, and line."""

    name: str  # full path
    children: list["StateSpec"] = field(default_factory=list)
    initial: str | None = None
    parallel: bool = False
    on_enter: list[Call] = field(default_factory=list)
    on_exit: list[Call] = field(default_factory=list)
    line: int | None = None

    @property
    def leaf(self) -> str:
        """The state's own name, the last part of its path."""
        return self.name.rsplit(SEP, 1)[-1]


@dataclass
class Behaviour:
    """A checked behaviour file: its gestures, settings, states, transitions and paths, plus the
    clutch and e-stop gestures (None when not set)."""

    path: str
    description: str
    gestures: GestureSet
    settings: dict
    initial: str
    states: list[StateSpec]
    transitions: list[TransitionSpec]
    paths: dict
    all_states: dict[str, StateSpec]
    clutch: Trigger | None = None  # the arm follows only while this gesture is held
    estop_gesture: Trigger | None = None  # this gesture's onset e-stops the arm
    warnings: list[str] = field(default_factory=list)  # file:line: what is valid but likely a mistake

    @property
    def triggers(self) -> set[str]:
        """Every trigger name the machine answers: the transitions' plus e-stop and reset."""
        return {t.trigger.name for t in self.transitions} | {ESTOP, "reset"}

    # -- building ------------------------------------------------------------------
    def _state_dicts(self, states: list[StateSpec], bind) -> list[dict]:
        out = []
        for s in states:
            d = {"name": s.leaf, "on_enter": [bind(c) for c in s.on_enter], "on_exit": [bind(c) for c in s.on_exit]}
            if s.children:
                kids = self._state_dicts(s.children, bind)
                if s.parallel:
                    d["parallel"] = kids
                else:
                    d["children"] = kids
                    d["initial"] = s.initial
            out.append(d)
        return out

    def _transition_dicts(self, bind) -> list[dict]:
        out = []
        for t in self.transitions:
            d = {
                "trigger": t.trigger.name,
                "source": t.source if len(t.source) > 1 else t.source[0],
                "dest": t.dest,
                "conditions": [bind(g) for g in t.guards if not g.negate],
                "unless": [bind(g) for g in t.guards if g.negate],
                "after": [bind(a) for a in t.actions],
            }
            out.append(d)
        out.append({"trigger": ESTOP, "source": "*", "dest": ESTOP})
        out.append({"trigger": "reset", "source": ESTOP, "dest": self.initial})
        return out

    def build(self, model, graph: bool = False, graph_engine: str = "mermaid"):
        """A transitions machine over ``model`` (callbacks get the model as their context)."""

        def bind(call: Call):
            fn, args = call.unit.fn, call.args

            def cb(*_a, **_k):
                return fn(model, *args)

            cb.__name__ = call.text
            return cb

        states = self._state_dicts(self.states, bind)
        states.append({"name": ESTOP, "on_enter": [bind(parse_call("hold", ACTIONS))]})
        # transitions does not run the initial state's on_enter when a machine is made; starting
        # from BOOT with the START trigger runs it like every other entry
        states.append({"name": BOOT})
        transitions = self._transition_dicts(bind)
        transitions.append({"trigger": START, "source": BOOT, "dest": self.initial})
        kw = dict(
            model=model,
            states=states,
            transitions=transitions,
            initial=BOOT,
            auto_transitions=False,
            ignore_invalid_triggers=True,
            queued=True,
        )
        if graph:
            return _GraphMachine(**kw, graph_engine=graph_engine, show_conditions=True)
        return _Machine(**kw)


# -- loading -------------------------------------------------------------------------


def _calls(doc: Doc, key: str, registry, what: str, check=None) -> list[Call]:
    out = []
    for text in doc.strings(key):
        try:
            out.append(parse_call(text, registry, check))
        except ValueError as e:
            raise doc.error(f"{what}: {e}") from None
    return out


@content_errors(file_arg=1)
def parse_behaviour(data, file: str, scene: Scene | None = None, gestures: GestureSet | None = None) -> Behaviour:
    """A :class:`Behaviour` from YAML data, with its scene and gesture files loaded relative to
    ``file`` unless given; a bad field is a :class:`ConfigError` at its line, several are
    :class:`~gesturefsm.yamlio.Problems` (each state and transition is read past a bad one)."""
    top = Doc(data, file, "behaviour", 1)
    found = Collector()
    with found.part():
        top.check_keys(
            ["version", "description", "gestures", "scene", "settings", "initial", "states", "transitions", "paths"]
        )
    with found.part():
        top.check_version(VERSION)
    before = len(found.errors)
    with found.part():
        if gestures is None:
            gpath = None
            if top.has("gestures"):
                value = top.string("gestures")
                gpath = shipped.reference(value, Path(file).parent, "gestures")
                if not gpath.exists():
                    raise top.error(f"gestures: {shipped.missing(value, gpath, 'gestures')}", "gestures")
            gestures = load_gestures(gpath)
    with found.part():
        if scene is None and top.has("scene"):  # the scene names resolve against when none is given
            from gesturefsm.robot.scene import load_scene

            value = top.string("scene")
            spath = shipped.reference(value, Path(file).parent, "scene")
            if not spath.exists():
                raise top.error(f"scene: {shipped.missing(value, spath, 'scene')}", "scene")
            scene = load_scene(spath)
    if len(found.errors) > before:  # every name below resolves against the scene and the gestures
        found.check()
    settings = dict(DEFAULT_SETTINGS)
    hand_gestures: dict[str, Trigger | None] = {}
    if top.has("settings"):
        sd = top.sub("settings")
        sd.check_keys(DEFAULT_SETTINGS)
        settings.update(read_limits(sd, BEHAVIOUR_LIMITS))
        for k in ("clutch", "estop_gesture"):
            v = sd.get(k)
            if v is None:
                continue
            try:
                hand_gestures[k] = hand_gesture(v) if isinstance(v, str) else None
            except ValueError:
                hand_gestures[k] = None
            if hand_gestures[k] is None or hand_gestures[k].gesture not in gestures.names:
                raise sd.error(
                    f"settings.{k}: {short(v)} is not a gesture of {gestures.path} "
                    "(optionally with a side: left:open_hand)",
                    k,
                )
            settings[k] = v
    gesture_names = set(gestures.names) | set(SPECIAL_GESTURES)
    hold_marks = set(gestures.hold_marks)
    mapping = scene.mapping if scene is not None else WorkspaceMapping()

    def check_call(call: Call) -> None:
        if call.unit.name == "switch_workspace" and call.args[0] not in mapping.workspaces:
            raise ValueError(
                f"switch_workspace: unknown workspace {call.args[0]!r} (known: {', '.join(mapping.workspaces)})"
            )
        if call.unit.name == "set_from_value" and call.args[0] not in {v.name for v in gestures.values}:
            raise ValueError(f"set_from_value: {call.args[0]!r} is not a value gesture of {gestures.path}")
        if (
            call.unit.name == "play" and call.args[0] and call.args[0] not in paths and paths_read
        ):  # play(nosuchpath) would play nothing, for ever; paths that failed to read are reported already
            raise ValueError(f"play: no path {call.args[0]!r} (paths: {', '.join(paths) or 'none'})")

    paths = {}
    paths_read = False
    with found.part():
        if top.has("paths"):
            paths = parse_paths(top.get("paths"), file, top.line, scene.poses if scene else {}, ACTIONS)
        paths_read = True

    all_states: dict[str, StateSpec] = {}

    def parse_states(items, prefix: str, where: Doc, key: str) -> list[StateSpec]:
        out = []
        for item in items:
            with found.part():
                spec = parse_state(item, prefix, where, key)
                out.append(spec)
        return out

    def parse_state(item, prefix: str, where: Doc, key: str) -> StateSpec:
        if isinstance(item, str):
            item = {"name": item, LINE: where.line_of(key)}
        sd = Doc(item, file, "state", where.line)
        name = sd.string("name", required=True)
        sd.what = f"state {name!r}"
        if SEP in name or name in (ESTOP, BOOT):
            raise sd.error(f"{sd.what}: a state name may not contain {SEP!r} or be {ESTOP!r} or {BOOT!r} (built in)")
        full = f"{prefix}{name}"
        if full in all_states:
            raise sd.error(f"{sd.what}: declared twice")
        spec = StateSpec(full, line=sd.line)
        all_states[full] = spec  # declared, so transitions naming it are not wrong too when its body is
        with found.part():
            sd.check_keys(["name", "description", "initial", "children", "parallel", "on_enter", "on_exit"])
        with found.part():
            spec.on_enter = _calls(sd, "on_enter", ACTIONS, sd.what, check_call)
        with found.part():
            spec.on_exit = _calls(sd, "on_exit", ACTIONS, sd.what, check_call)
        if sd.has("children") and sd.has("parallel"):
            raise sd.error(f"{sd.what}: give children or parallel, not both")
        kids = sd.list("children") or sd.list("parallel")
        spec.parallel = sd.has("parallel")
        if kids:
            spec.children = parse_states(kids, f"{full}{SEP}", sd, "parallel" if spec.parallel else "children")
            if not spec.parallel:
                init = sd.string("initial")
                if init is None:
                    raise sd.error(f"{sd.what}: has children but no initial state")
                if init not in {c.leaf for c in spec.children}:
                    raise sd.error(
                        f"{sd.what}: initial {init!r} is not one of its children "
                        f"({', '.join(c.leaf for c in spec.children)})"
                    )
                spec.initial = init
        elif sd.has("initial"):
            raise sd.error(f"{sd.what}: initial is only for states with children")
        return spec

    states: list[StateSpec] = []
    with found.part():
        states = parse_states(top.list("states", required=True), "", top, "states")
        if not all_states:
            raise top.error("behaviour: no states")
    if not all_states:  # nothing below can be read without states
        found.check()
    initial = None
    with found.part():
        initial = top.string("initial")
        if initial is None:
            raise top.error("behaviour: missing the initial state (initial: NAME)")
        if initial not in all_states:
            raise top.error(f"behaviour: initial state {initial!r} is not declared (states: {', '.join(all_states)})")

    def state_ref(doc: Doc, name, what: str, allow_star=False) -> str:
        if allow_star and name == "*":
            return "*"
        if not isinstance(name, str) or name not in all_states:
            hint = did_you_mean(str(name), all_states)
            raise doc.error(
                f"{doc.what}: {what} {name!r} is not a state{hint} (states are named by path, "
                f"e.g. {next(iter(all_states))!r})"
            )
        return name

    def parse_transition(item) -> TransitionSpec:
        td = Doc(item, file, "transition", top.line)
        td.check_keys(["trigger", "source", "dest", "guard", "unless", "actions", "description"])
        try:
            trig = parse_trigger(td.require("trigger"))
        except ValueError as e:
            raise td.error(f"transition: {e}") from None
        td.what = f"transition {trig.text!r}"
        if trig.gesture in (ESTOP, "reset"):  # a user transition on estop left the machine live while stopped
            raise td.error(
                f"{td.what}: {trig.gesture} is built in (every state -> {ESTOP}, {ESTOP} -> the initial "
                "state); a behaviour may not add transitions on it",
                "trigger",
            )
        if trig.side is not None and trig.gesture not in gesture_names:
            hint = did_you_mean(trig.gesture, gesture_names)
            raise td.error(f"{td.what}: unknown gesture {trig.gesture!r}{hint} (gestures of {gestures.path})")
        if trig.kind == "hold" and trig.hold_s not in hold_marks:
            raise td.error(
                f"{td.what}: the gesture file emits hold events at "
                f"{', '.join(f'{m:g}' for m in sorted(hold_marks))} s, not {trig.hold_s:g} s"
            )
        src = td.get("source", "*")
        sources = [state_ref(td, s, "source", allow_star=True) for s in (src if isinstance(src, list) else [src])]
        dest = td.get("dest")
        if dest is not None:
            dest = state_ref(td, dest, "dest")
        guards = _calls(td, "guard", GUARDS, td.what) + [
            Call(c.unit, c.args, True, c.text) for c in _calls(td, "unless", GUARDS, td.what)
        ]
        actions = _calls(td, "actions", ACTIONS, td.what, check_call)
        if trig.gesture in ("unknown", "no_hand"):
            unsafe = [a.unit.name for a in actions if not a.unit.safe]
            if unsafe:
                raise td.error(
                    f"{td.what}: {trig.gesture} may only stop or observe; "
                    f"{', '.join(unsafe)} would act on a recognition nobody made"
                )
        return TransitionSpec(trig, sources, dest, guards, actions, td.line)

    transitions = []
    items: list = []
    with found.part():
        items = top.list("transitions")
    for item in items:
        with found.part():
            transitions.append(parse_transition(item))

    # every declared state must be entered somehow: the initial state, a transition's dest,
    # an initial child or parallel region of an entered state, or an ancestor of one
    entered: set[str] = set()
    # a transition that failed to read still leads to its dest: one mistake, reported once
    todo = [initial] + [
        item.get("dest") for item in items if isinstance(item, dict) and isinstance(item.get("dest"), str)
    ]
    while todo:
        name = todo.pop()
        if name in entered or name not in all_states:  # None: an initial already reported
            continue
        entered.add(name)
        spec = all_states[name]
        if SEP in name:
            todo.append(name.rsplit(SEP, 1)[0])
        if spec.parallel:
            todo += [c.name for c in spec.children]
        elif spec.children and spec.initial:
            todo.append(f"{name}{SEP}{spec.initial}")
    if initial in all_states:  # else every state would read as never reached
        for name, spec in all_states.items():
            if name not in entered:
                found.errors.append(
                    ConfigError(
                        f"state {name!r} is never reached: no transition leads to it and it is not an initial state",
                        file,
                        spec.line,
                    )
                )
    found.check()

    b = Behaviour(
        file,
        top.string("description", ""),
        gestures,
        settings,
        initial,
        states,
        transitions,
        paths,
        all_states,
        hand_gestures.get("clutch"),
        hand_gestures.get("estop_gesture"),
        [
            f"{file}:{t.line}: warning: transition {t.trigger.text!r} does nothing: no dest and no actions"
            for t in transitions
            if t.dest is None and not t.actions
        ],
    )
    return b


@content_errors()
def load_behaviour(path: str | Path, scene: Scene | None = None, gestures: GestureSet | None = None) -> Behaviour:
    """The behaviour in a YAML file; a missing or bad file is a :class:`ConfigError`."""
    path = shipped.resolve(path)
    if not path.exists():
        raise ConfigError("no such behaviour file", str(path))
    return parse_behaviour(load_yaml(path), str(path), scene, gestures)
