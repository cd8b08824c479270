"""Loading synthetic-hand scripts from YAML, with ``file:line`` errors."""

from __future__ import annotations

from pathlib import Path

from gesturefsm.errors import ConfigError, content_errors
from gesturefsm.hand.variability import Variability
from gesturefsm.yamlio import KEY_LINES, LINE, load_yaml, short, strip_lines

# field: (kind, low, high, low_open) of a script's variability; None means the default draw
_RANGES = {
    "seed": ("int", 0, 2**63 - 1, False),
    "hand_scale": ("num?", 0.5, 2.0, False),
    "speed": ("num?", 0.0, 10.0, True),
    "pose_jitter_deg": ("num", 0.0, 90.0, False),
    "tremor_deg": ("num", 0.0, 45.0, False),
    "noise_m": ("num", 0.0, 0.1, False),
    "noise_corr": ("num", 0.0, 0.999, False),
    "rate_hz": ("num", 1.0, 1000.0, False),
    "timestamp_jitter_s": ("num", 0.0, 0.1, False),
    "drop_prob": ("num", 0.0, 0.99, False),
    "dip_prob": ("num", 0.0, 1.0, False),
    "side": ("side", None, None, False),
}


def _check_variability(var: dict, path: str) -> None:
    """Each field of the right type and range, or an error at its line: a rate that is not
    positive would never advance the clock, a zero speed divide by zero, a seed that is not a
    whole number seed nothing."""
    lines = var.get(KEY_LINES, {})
    for k, v in var.items():
        if k in (LINE, KEY_LINES):
            continue
        kind, lo, hi, open_lo = _RANGES[k]
        line = lines.get(k, var.get(LINE))
        if kind == "side":
            if v not in ("left", "right"):
                raise ConfigError(f"variability.side must be left or right, got {short(v)}", path, line)
            continue
        if v is None and kind == "num?":
            continue
        ok = not isinstance(v, bool) and (isinstance(v, int) if kind == "int" else isinstance(v, (int, float)))
        if not ok or v != v:
            what = "a whole number" if kind == "int" else "a number"
            raise ConfigError(f"variability.{k} must be {what}, got {short(v)}", path, line)
        if v < lo or v > hi or (open_lo and v == lo):
            low = f"> {lo:g}" if open_lo else f">= {lo:g}"
            raise ConfigError(f"variability.{k} must be {low} and <= {hi:g}, got {short(v)}", path, line)


@content_errors()
def load_script(path: str | Path) -> tuple[list[dict], dict]:
    """A script file: a list of steps, or ``{steps: [...], variability: {...}}``.

    Returns the steps (each with ``__line__``) and the variability overrides.
    """
    doc = load_yaml(path)
    var: dict = {}
    if isinstance(doc, dict):
        var = doc.get("variability") or {}
        if not isinstance(var, dict):
            raise ConfigError("variability must be a mapping", str(path), doc.get(LINE))
        fields = Variability.__dataclass_fields__
        for k in var:
            if k not in (LINE, KEY_LINES) and k not in fields:
                raise ConfigError(
                    f"unknown variability field {short(k)} (known: {', '.join(fields)})", str(path), var.get(LINE)
                )
        _check_variability(var, str(path))
        var = strip_lines(var)
        doc = doc.get("steps")
    if not isinstance(doc, list) or not doc:
        raise ConfigError("a script is a non-empty list of steps (or a mapping with steps:)", str(path), 1)
    return doc, var
