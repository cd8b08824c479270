"""What may change while the loop runs (the dashboard's configuration page), and saving it as YAML.

Settings are read from the engine once (the gesture file's thresholds, the same
ones ``gesturefsm tune`` searches; the abstention threshold of a learned model;
the workspace mapping) and applied through :meth:`Engine.apply_setting` between
ticks, never from a UI thread. A changed gesture file is re-parsed as a whole, so the recognizer
only ever runs a file ``gesturefsm check`` would accept.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path

import yaml

from gesturefsm.recognize.rules.gestureset import parse_gestures
from gesturefsm.recognize.rules.thresholds import Threshold


@dataclass
class Setting:
    """One live setting: its key, label, current value, and range and step (numbers) or choices."""

    key: str  # "gestures:<path>" | "mapping:scale" | "mapping:workspace" | ...
    label: str
    value: float | str | bool
    lo: float = 0.0
    hi: float = 1.0
    step: float = 0.01
    choices: tuple = ()

    @property
    def kind(self) -> str:
        """``choice``, ``bool`` or ``float``: how the setting is edited."""
        if self.choices:
            return "choice"
        return "bool" if isinstance(self.value, bool) else "float"

    def nudged(self, direction: int):
        """The value one step left (-1) or right (+1), clamped; choices and switches cycle."""
        if self.kind == "bool":
            return not self.value
        if self.kind == "choice":
            i = self.choices.index(self.value)
            return self.choices[(i + direction) % len(self.choices)]
        return round(min(self.hi, max(self.lo, float(self.value) + direction * self.step)), 4)


def read_settings(engine) -> list[Setting]:
    """Every live setting of ``engine``, with its current value."""
    out = []
    raw = engine.behaviour.gestures.raw
    for th in Threshold.every(raw):
        if not th.present(raw):
            continue
        v = float(th.get(raw))
        if th.path[0] == "static":
            lo, hi, step = v - 1.0, v + 1.0, 0.05
        else:
            lo, hi, step = 0.0, 1.0, 0.01
        out.append(Setting(th.key, th.label(raw), v, lo, hi, step))
    below = engine.recognizer.abstain_below
    if below is not None:
        out.append(Setting("model:max_prob", "abstain under probability", float(below), 0.0, 1.0, 0.05))
    m = engine.ctx.mapping
    out.append(Setting("mapping:scale", "mapping scale", float(m.scale), 0.2, 4.0, 0.1))
    out.append(Setting("mapping:workspace", "workspace", m.workspace, choices=tuple(m.workspaces)))
    out.append(Setting("mapping:fixed_orientation", "fixed tool orientation", bool(m.fixed_orientation)))
    return out


def apply_setting(engine, key: str, value) -> None:
    """Change one setting in the running engine (from the loop's thread: use
    :meth:`Engine.apply_setting`)."""
    if key.startswith("gestures:"):
        gs = engine.behaviour.gestures
        raw = copy.deepcopy(gs.raw)
        Threshold.from_key(key).set(raw, float(value))
        new = parse_gestures(raw, gs.path)
        engine.recognizer.set_gestures(new)  # latches keep their state: nothing is dropped
        engine.behaviour.gestures = new
    elif key == "model:max_prob":
        engine.recognizer.set_abstain_below(float(value))
    elif key.startswith("mapping:"):
        name = key.split(":", 1)[1]
        engine.ctx.mapping = engine.ctx.mapping.with_(**{name: value})
        engine.ctx.motion.reanchor()  # no jump: the next follow starts from here
    else:
        raise KeyError(f"no live setting {key!r}")


def save_settings(engine, folder: str | Path) -> list[Path]:
    """``folder/gestures.yaml`` (a whole gesture file) and ``folder/mapping.yaml`` (a scene's
    ``mapping:`` block) with the live values."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    gs = engine.behaviour.gestures
    g = folder / "gestures.yaml"
    g.write_text(f"# saved from the dashboard; started from {gs.path}\n" + yaml.safe_dump(gs.raw, sort_keys=False))
    m = engine.ctx.mapping
    mp = folder / "mapping.yaml"
    block = {
        "mapping": {
            "workspace": m.workspace,
            "scale": float(m.scale),
            "fixed_orientation": bool(m.fixed_orientation),
            "point": m.point,
        }
    }
    mp.write_text("# saved from the dashboard: paste into a scene file\n" + yaml.safe_dump(block, sort_keys=False))
    return [g, mp]
