"""The dashboard's panels as plain text: testable without a terminal, and readable over SSH."""

from __future__ import annotations

import numpy as np

from gesturefsm.hand.features import FEATURE_INDEX


def hand_view(values: dict, width: int = 34, height: int = 11) -> str:
    """Top view of the right hand over the interaction box (x right, z towards the user)."""
    grid = [[" "] * width for _ in range(height)]
    for r in (0, height - 1):
        grid[r] = ["-"] * width
    for row in grid:
        row[0] = row[-1] = "|"
    v = values.get("right")
    if v is None:
        return "\n".join("".join(r) for r in grid) + "\n  no hand"

    def put(x, z, ch):
        c = int((x + 0.15) / 0.30 * (width - 1))
        r = int((z + 0.12) / 0.24 * (height - 1))
        if 0 <= r < height and 0 <= c < width:
            grid[r][c] = ch

    for f in ("thumb", "index", "middle", "ring", "pinky"):
        put(v[FEATURE_INDEX[f"tip.{f}.x"]], v[FEATURE_INDEX[f"tip.{f}.z"]], f[0])
    y = v[FEATURE_INDEX["palm.y"]]
    marker = "O" if y < 0.15 else "o" if y < 0.25 else "."   # eq. 7.8: nearer the sensor, bigger
    put(v[FEATURE_INDEX["palm.x"]], v[FEATURE_INDEX["palm.z"]], marker)
    return "\n".join("".join(r) for r in grid) + f"\n  palm height {y * 100:4.1f} cm"


def joint_bars(q: np.ndarray, lo: np.ndarray, hi: np.ndarray, width: int = 20) -> str:
    rows = []
    for i, (a, l, h) in enumerate(zip(q, lo, hi)):
        pos = int((a - l) / (h - l) * (width - 1))
        bar = "".join("|" if k == pos else "-" for k in range(width))
        rows.append(f"j{i + 1} [{bar}] {np.degrees(a):7.1f} deg")
    return "\n".join(rows)


def gesture_bars(active: dict, probabilities: dict | None = None, width: int = 12) -> str:
    """One line per gesture: on/off, and the probability bar of a learned recognizer."""
    rows = []
    for name, on in active.items():
        p = (probabilities or {}).get(name)
        bar = "" if p is None else " " + "#" * int(round(p * width)) + "." * (width - int(round(p * width))) \
            + f" {p:4.2f}"
        rows.append(f"{'#' if on else '.'} {name:12s}{bar}")
    return "\n".join(rows)


def playback_bar(requested: float, reached: float, length: float, width: int = 40) -> str:
    """``[----R===T------]``: R the position asked for, T where the tool is (``X`` both)."""
    if length <= 0:
        return "[" + "-" * width + "]"
    cells = ["-"] * width
    r = int(round(requested / length * (width - 1)))
    t = int(round(reached / length * (width - 1)))
    for k in range(min(r, t), max(r, t)):
        cells[k] = "="
    cells[r] = "R"
    cells[t] = "X" if t == r else "T"
    return "[" + "".join(cells) + "]"
