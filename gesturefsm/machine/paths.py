"""Paths for playback (thesis 7.1.4): poses with actions at points, in YAML.

paths:
  demo:
    speed: 0.1            # m/s along the path
    points:
      - {pose: home}
      - {position: [0.5, 0.2, 0.1], action: attach}
      - {position: [0.5, -0.2, 0.1], action: detach}
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gesturefsm.yamlio import Doc


@dataclass
class Path:
    """A playback path: its points (N, 3) in the base frame (m), actions at point indices, speed (m/s)."""

    name: str
    points: np.ndarray  # (N, 3) base frame, m
    actions: dict[int, str] = field(default_factory=dict)
    speed: float = 0.1

    def __post_init__(self):
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self.cum = np.concatenate(([0.0], np.cumsum(seg)))

    @property
    def length(self) -> float:
        """The path's arc length (m)."""
        return float(self.cum[-1])

    def at(self, s: float) -> np.ndarray:
        """The point at arc length ``s`` (clamped to the path)."""
        s = float(np.clip(s, 0.0, self.length))
        k = int(np.searchsorted(self.cum, s, side="right") - 1)
        k = min(k, len(self.points) - 2)
        seg = self.cum[k + 1] - self.cum[k]
        u = 0.0 if seg <= 0 else (s - self.cum[k]) / seg
        return self.points[k] + u * (self.points[k + 1] - self.points[k])

    def project(self, p: np.ndarray) -> float:
        """Arc length of the path point nearest to ``p`` (where the tool has got to)."""
        a, b = self.points[:-1], self.points[1:]
        d = b - a
        den = np.maximum((d * d).sum(1), 1e-12)
        u = np.clip(((p - a) * d).sum(1) / den, 0.0, 1.0)
        k = int(np.argmin(np.linalg.norm(a + u[:, None] * d - p, axis=1)))
        return float(self.cum[k] + u[k] * np.sqrt(den[k]))

    def actions_between(self, s0: float, s1: float) -> list[str]:
        """Actions of the points passed when moving forward from ``s0`` to ``s1``."""
        return [a for k, a in sorted(self.actions.items()) if s0 < self.cum[k] <= s1 or (s0 == 0 == self.cum[k] < s1)]


def parse_paths(data, file: str, line: int | None, poses: dict[str, np.ndarray], actions) -> dict[str, Path]:
    """The paths of a behaviour's ``paths`` section: points from the scene's ``poses`` or given
    positions, actions checked against ``actions``; errors at their line."""
    doc = Doc(data, file, "paths", line)
    out = {}
    for name in doc.keys():
        pd = doc.sub(name, f"path {name!r}")
        pd.check_keys(["speed", "points"])
        pts, acts = [], {}
        for i, item in enumerate(pd.list("points", required=True)):
            p = Doc(item, file, f"path {name!r} point {i + 1}", pd.line)
            p.check_keys(["pose", "position", "action"])
            if p.has("pose") == p.has("position"):
                raise p.error(f"{p.what}: give exactly one of pose (a named pose) or position [x, y, z]")
            if p.has("pose"):
                pose = p.string("pose")
                if pose not in poses:
                    raise p.error(f"{p.what}: unknown pose {pose!r} (poses of the scene: {', '.join(poses) or 'none'})")
                pts.append(poses[pose])
            else:
                v = p.get("position")
                if not (
                    isinstance(v, list)
                    and len(v) == 3
                    and all(isinstance(a, (int, float)) for a in v)
                    and np.isfinite(np.array(v, float)).all()
                ):
                    raise p.error(f"{p.what}.position must be [x, y, z] of finite numbers, got {str(v)[:60]}")
                pts.append(np.array(v, float))
            if p.has("action"):
                a = p.string("action")
                if a not in actions:
                    raise p.error(f"{p.what}: {actions.unknown_message(a)}")
                acts[i] = a
        if len(pts) < 2:
            raise pd.error(f"{pd.what}: a path needs at least two points")
        out[name] = Path(name, np.array(pts), acts, pd.number("speed", 0.1, min=0.005, max=1.0))
    return out
