"""Actions and guards: small named units the YAML refers to, ``name(arg, ...)``.

Each registers with its parameter types; the behaviour loader checks names and
arguments at load time, so a typo is a ``file:line`` error, not a surprise at run
time. ``safe`` actions only stop or observe: they are the only ones a behaviour
may attach to ``unknown`` / ``no_hand`` triggers.
"""

from __future__ import annotations

import math

import re
from dataclasses import dataclass
from collections.abc import Callable

from gesturefsm.registry import Registry

ACTIONS: Registry = Registry("action")
GUARDS: Registry = Registry("guard")
OBJECT_KINDS = ("any", "box", "drawer", "button")


@dataclass(frozen=True)
class Param:
    """One parameter of an action or guard: its name, type (float, str, or allowed words), default."""

    name: str
    type: type | tuple  # float, str, or a tuple of allowed words
    default: object = None

    @property
    def required(self) -> bool:
        """True when the parameter has no default."""
        return self.default is None


@dataclass(frozen=True)
class Unit:
    """A registered action or guard: its name, function, parameters, whether it is safe, and its doc."""

    name: str
    fn: Callable
    params: tuple[Param, ...] = ()
    safe: bool = False
    doc: str = ""


def action(name: str, *params: Param, safe: bool = False):
    """Register the decorated function as the action ``name`` with ``params``; ``safe`` ones only
    stop or observe."""

    def deco(fn):
        ACTIONS.register(name, Unit(name, fn, params, safe, (fn.__doc__ or "").strip()))
        return fn

    return deco


def guard(name: str, *params: Param):
    """Register the decorated function as the guard ``name`` with ``params`` (guards are safe)."""

    def deco(fn):
        GUARDS.register(name, Unit(name, fn, params, True, (fn.__doc__ or "").strip()))
        return fn

    return deco


_CALL = re.compile(r"^\s*(!)?\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\((.*)\))?\s*$")


@dataclass(frozen=True)
class Call:
    """A checked call of an action or guard from YAML: the unit, its arguments, whether negated
    (``!guard``), and the text written."""

    unit: Unit
    args: tuple
    negate: bool = False
    text: str = ""


def parse_call(text: str, registry: Registry, extra_check=None) -> Call:
    """``name``, ``name(a, b)`` or (guards) ``!name(...)`` -> a checked :class:`Call`; ValueError otherwise."""
    m = _CALL.match(text) if isinstance(text, str) else None
    if not m:
        raise ValueError(f"{text!r} is not of the form name or name(arg, ...)")
    neg, name, argtext = m.groups()
    if neg and registry is not GUARDS:
        raise ValueError(f"only guards can be negated with '!': {text!r}")
    if name not in registry:
        raise ValueError(registry.unknown_message(name))
    unit = registry.get(name)
    raw = [a.strip() for a in argtext.split(",")] if argtext and argtext.strip() else []
    if len(raw) > len(unit.params):
        raise ValueError(
            f"{name} takes at most {len(unit.params)} argument(s) "
            f"({', '.join(p.name for p in unit.params) or 'none'}), got {len(raw)}"
        )
    args = []
    for i, p in enumerate(unit.params):
        if i >= len(raw):
            if p.required:
                raise ValueError(f"{name} needs its argument {p.name!r}")
            args.append(p.default)
            continue
        a = raw[i]
        if p.type is float:
            try:
                v = float(a)
            except ValueError:
                raise ValueError(f"{name}: argument {p.name!r} must be a number, got {a!r}") from None
            if not math.isfinite(v):  # step_move(left, nan) left the target NaN for the rest of the run
                raise ValueError(f"{name}: argument {p.name!r} must be a finite number, got {a!r}")
            args.append(v)
        elif isinstance(p.type, tuple):
            if a not in p.type:
                raise ValueError(f"{name}: argument {p.name!r} must be one of {', '.join(p.type)}, got {a!r}")
            args.append(a)
        else:
            args.append(a)
    call = Call(unit, tuple(args), bool(neg), text.strip())
    if extra_check is not None:
        extra_check(call)
    return call
