"""The dashboard's panels as plain text: testable without a terminal, and readable over SSH."""

from __future__ import annotations

import numpy as np

from gesturefsm.hand.features import FEATURE_INDEX


# the part of the sensor's space the top view spans (m): the hands of the shipped operators and of
# mmhgr's users stay within it; a point beyond it is drawn on the border, never dropped
HAND_X_M = (-0.25, 0.25)  # left - right
HAND_Z_M = (-0.2, 0.15)  # away from the user - towards


def hand_view(values: dict, width: int = 34, height: int = 11) -> str:
    """Top view of the right hand over the interaction box (x right, z towards the user): the
    fingertips by their initials, the palm as ``O`` (near the sensor), ``o`` or ``.`` (far).
    A point outside the box sits on its border, and the last line says so."""
    grid = [[" "] * width for _ in range(height)]
    for r in (0, height - 1):
        grid[r] = ["-"] * width
    for row in grid:
        row[0] = row[-1] = "|"
    v = values.get("right")
    if v is None:
        return "\n".join("".join(r) for r in grid) + "\n  no hand"
    outside = []

    def put(x, z, ch):
        c = (x - HAND_X_M[0]) / (HAND_X_M[1] - HAND_X_M[0]) * (width - 3) + 1
        r = (z - HAND_Z_M[0]) / (HAND_Z_M[1] - HAND_Z_M[0]) * (height - 3) + 1
        cc, rr = min(max(int(round(c)), 0), width - 1), min(max(int(round(r)), 0), height - 1)
        if (cc, rr) != (int(round(c)), int(round(r))) or cc in (0, width - 1) or rr in (0, height - 1):
            outside.append(ch)
        grid[rr][cc] = ch

    for f in ("thumb", "index", "middle", "ring", "pinky"):
        put(v[FEATURE_INDEX[f"tip.{f}.x"]], v[FEATURE_INDEX[f"tip.{f}.z"]], f[0])
    y = v[FEATURE_INDEX["palm.y"]]
    marker = "O" if y < 0.15 else "o" if y < 0.25 else "."  # eq. 7.8: nearer the sensor, bigger
    put(v[FEATURE_INDEX["palm.x"]], v[FEATURE_INDEX["palm.z"]], marker)
    edge = ", at the edge" if outside else ""
    return "\n".join("".join(r) for r in grid) + f"\n  palm height {y * 100:4.1f} cm{edge}"


def joint_bars(q: np.ndarray, lo: np.ndarray, hi: np.ndarray, width: int = 20) -> str:
    """One line a joint: its position between its limits as a bar, and its angle (deg)."""
    rows = []
    for i, (a, l, h) in enumerate(zip(q, lo, hi)):
        pos = int((a - l) / (h - l) * (width - 1))
        bar = "".join("|" if k == pos else "-" for k in range(width))
        rows.append(f"j{i + 1} [{bar}] {np.degrees(a):7.1f} deg")
    return "\n".join(rows)


def gesture_bars(
    active: dict, probabilities: dict | None = None, width: int = 12, rows: int | None = None, columns: int = 80
) -> str:
    """One line per gesture: on/off, and the probability bar of a learned recognizer.

    With ``rows``: names alone (rules) go into two columns when ``columns`` allows and one
    does not fit; otherwise what is on comes first, then the most probable, and the rest
    is counted on the last line, so the gestures that matter are never cut off."""
    probs = probabilities or {}
    names = list(active)
    if rows is not None and len(names) > rows and not probs and columns >= 32 and (len(names) + 1) // 2 <= rows:
        half = (len(names) + 1) // 2
        cells = [f"{'#' if active[n] else '.'} {n:13s}" for n in names]
        return "\n".join(
            (cells[i] + (" " + cells[i + half] if i + half < len(cells) else "")).rstrip() for i in range(half)
        )
    if rows is not None and len(names) > rows:
        order = {n: i for i, n in enumerate(names)}
        names.sort(key=lambda n: (not active[n], -probs.get(n, 0.0), order[n]))
    lines = []
    for name in names:
        p = probs.get(name)
        bar = (
            ""
            if p is None
            else " " + "#" * int(round(p * width)) + "." * (width - int(round(p * width))) + f" {p:4.2f}"
        )
        lines.append(f"{'#' if active[name] else '.'} {name:12s}{bar}")
    if rows is not None and len(lines) > rows:
        lines = lines[: max(rows - 1, 0)] + [f"  ... {len(lines) - max(rows - 1, 0)} more, all off"]
    return "\n".join(lines)


def event_line(e) -> str:
    """One event for the log: times to 2 decimals; the special gestures (none, unknown,
    no_hand) are states the hand is in, not gestures that start and end."""
    from gesturefsm.recognize.events import SPECIAL

    if e.gesture in SPECIAL:
        return f"{e.t:7.2f} {e.side:5s} now    {e.gesture}"
    extra = f" {e.held_s:.1f} s" if e.kind == "hold" else ""
    return f"{e.t:7.2f} {e.side:5s} {e.kind:6s} {e.gesture}{extra}"


def latest_lines(lines: list[str], width: int, rows: int) -> list[str]:
    """The newest of ``lines`` that fit ``rows`` rows of ``width`` columns, oldest first, less
    the indent they share (the times stay aligned): a line wider than the panel takes the rows
    it wraps to, so the newest is never pushed out."""
    tail = list(lines)[-rows:] if rows > 0 else []
    indent = min((len(x) - len(x.lstrip()) for x in tail), default=0)
    out, used = [], 0
    for line in reversed(tail):
        line = line[indent:].rstrip()
        need = max(-(-len(line) // max(width, 1)), 1)
        if used + need > rows:
            break
        out.append(line)
        used += need
    return out[::-1]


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
