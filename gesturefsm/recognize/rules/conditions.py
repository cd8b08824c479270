"""The condition kinds a static gesture is built from, by the key gesture YAML uses.

A static gesture (``static:`` in a gesture file) is an AND of conditions; each key of
the gesture other than ``name``, ``description`` and ``hold`` names a condition kind
registered here, and its value says what to test:

- ``open`` / ``closed``: fingers (``open: [index, middle]``), each a latch on its
  opening (``oc.<finger>``) with the thresholds of ``latches.open.<finger>``;
- ``touch`` / ``apart``: fingertip pairs (``touch: [thumb_index]``), each a latch on
  their normalised distance (``distn.<pair>``) with ``latches.touch``'s thresholds;
- ``when``: any feature above or below a threshold (``{feature, above|below, off}``).

A kind is a function ``(gesture, key, defaults) -> [(Latch, wanted state), ...]`` that
reads its own key of the gesture's :class:`~gesturefsm.yamlio.Doc` and raises
``gesture.error(...)`` (file and line) on a bad value. A new kind is one function
in a module of its own and its entry point in ``gesturefsm.conditions`` (``raised =
"my_package.conditions:raised"``), as this module's own kinds are named in gesturefsm's
``pyproject.toml``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from gesturefsm.hand.features import FEATURE_INDEX, PAIR_NAMES
from gesturefsm.hand.frame import FINGERS
from gesturefsm.registry import Registry, did_you_mean
from gesturefsm.yamlio import Doc


@dataclass(frozen=True)
class Latch:
    """A hysteresis boolean over one feature.

    ``above``: turns on when value >= ``on``, off when value < ``off`` (on >= off).
    Otherwise: on when value <= ``on``, off when value > ``off`` (on <= off).
    """

    feature: str
    above: bool
    on: float
    off: float


@dataclass
class LatchDefaults:
    """The thresholds a gesture file's ``latches:`` block gives its conditions: (on, off) per
    finger for ``open``/``closed``, per fingertip pair (and a default) for ``touch``/``apart``."""

    fingers: dict[str, tuple[float, float]] = field(default_factory=dict)
    pairs: dict[str, tuple[float, float]] = field(default_factory=dict)
    pair_default: tuple[float, float] | None = None


Condition = Callable[[Doc, str, LatchDefaults], list[tuple[Latch, bool]]]
# the entry points of ``gesturefsm.conditions``: this module's own kinds, and any plugin's
CONDITIONS: Registry[Condition] = Registry("static condition kind", "gesturefsm.conditions")


def condition_kinds() -> Registry[Condition]:
    """:data:`CONDITIONS`: every condition kind by the key gesture YAML uses."""
    return CONDITIONS


def feature(doc: Doc, name: str) -> str:
    """``name`` if it is a feature; else an error at ``doc``'s line with the closest name."""
    if name not in FEATURE_INDEX:
        hint = did_you_mean(name, FEATURE_INDEX)
        raise doc.error(f"{doc.what}: unknown feature {name!r}{hint} (`gesturefsm features --names` lists them)")
    return name


def thresholds(doc: Doc, above: bool, on_key: str = "on", off_key: str = "off") -> tuple[float, float]:
    """A latch's (on, off) from ``doc``; ``off`` defaults to ``on``, and must lie on the side
    that gives the latch its hysteresis."""
    on = doc.number(on_key, required=True)
    off = doc.number(off_key, on)
    if above and on < off:
        raise doc.error(
            f"{doc.what}: on {on} is below off {off}; a rising condition needs on >= off "
            "(it turns on at 'on' and stays on until it falls under 'off')"
        )
    if not above and on > off:
        raise doc.error(
            f"{doc.what}: on {on} is above off {off}; a falling condition needs on <= off "
            "(it turns on under 'on' and stays on until it rises over 'off')"
        )
    return on, off


def _fingers(g: Doc, key: str, defaults: LatchDefaults, want: bool) -> list[tuple[Latch, bool]]:
    out = []
    for f in g.strings(key):
        if f not in FINGERS:
            raise g.error(f"{g.what}: unknown finger {f!r} (fingers: {', '.join(FINGERS)})")
        if f not in defaults.fingers:
            raise g.error(f"{g.what}: '{key}: {f}' needs latches.open.{f} thresholds")
        out.append((Latch(f"oc.{f}", True, *defaults.fingers[f]), want))
    return out


def _pair(doc: Doc, text: str) -> str:
    a, _, b = text.partition("_")
    for cand in (f"{a}_{b}", f"{b}_{a}"):
        if cand in PAIR_NAMES:
            return cand
    raise doc.error(f"{doc.what}: unknown fingertip pair {text!r} (e.g. thumb_index, middle_ring)")


def _pairs(g: Doc, key: str, defaults: LatchDefaults, want: bool) -> list[tuple[Latch, bool]]:
    out = []
    for text in g.strings(key):
        pair = _pair(g, text)
        thr = defaults.pairs.get(pair, defaults.pair_default)
        if thr is None:
            raise g.error(f"{g.what}: '{key}: {text}' needs latches.touch thresholds")
        out.append((Latch(f"distn.{pair}", False, *thr), want))
    return out


def open_fingers(g: Doc, key: str, defaults: LatchDefaults) -> list[tuple[Latch, bool]]:
    """These fingers are open."""
    return _fingers(g, key, defaults, True)


def closed_fingers(g: Doc, key: str, defaults: LatchDefaults) -> list[tuple[Latch, bool]]:
    """These fingers are closed."""
    return _fingers(g, key, defaults, False)


def touching(g: Doc, key: str, defaults: LatchDefaults) -> list[tuple[Latch, bool]]:
    """These fingertip pairs touch."""
    return _pairs(g, key, defaults, True)


def apart(g: Doc, key: str, defaults: LatchDefaults) -> list[tuple[Latch, bool]]:
    """These fingertip pairs are apart."""
    return _pairs(g, key, defaults, False)


def when(g: Doc, key: str, defaults: LatchDefaults) -> list[tuple[Latch, bool]]:
    """Features above or below thresholds: ``[{feature, above | below, off}, ...]``."""
    out = []
    for cond in g.list(key):
        c = Doc(cond, g.file, f"{g.what} condition", g.line)
        c.check_keys(["feature", "above", "below", "off"])
        feat = feature(c, c.string("feature", required=True))
        if c.has("above") == c.has("below"):
            raise c.error(f"{c.what}: give exactly one of above / below")
        above = c.has("above")
        out.append((Latch(feat, above, *thresholds(c, above, "above" if above else "below", "off")), True))
    return out


def kinds_in_words() -> str:
    """The registered kinds as a sentence's list: ``open, closed, touch, apart or when``."""
    names = condition_kinds().names()
    return ", ".join(names[:-1]) + f" or {names[-1]}" if len(names) > 1 else names[0]
