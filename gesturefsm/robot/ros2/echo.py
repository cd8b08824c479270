"""``gesturefsm robot-echo --ros2``: show what travels on the configured topics.

For setting up a real arm: it connects where the backend would and prints, per
topic, what arrives decoded (the arm's joint states, object poses, contacts) and
what is sent to it (commands, the tool, from whichever program sends them), plus
every sample it had to refuse and why. It publishes nothing.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np

from gesturefsm.robot.ros2.config import Ros2Config
from gesturefsm.robot.ros2.link import Link
from gesturefsm.robot.ros2.messages import FLOAT64_ARRAY, JOINT_STATE, POSE, STRING, TRAJECTORY, TWIST
from gesturefsm.robot.scene import Scene


def _fmt(v) -> str:
    return "[" + " ".join(f"{x:+.4f}" for x in np.asarray(v, float)) + "]"


def watch(
    cfg: Ros2Config,
    scene: Scene | None,
    seconds: float,
    say: Callable[[str], None],
    min_interval_s: float = 0.5,
    stop: threading.Event | None = None,
) -> dict:
    """Listen for ``seconds`` (or until ``stop`` is set); print each topic at most every
    ``min_interval_s``. Returns the counts."""
    from gesturefsm.robot.ros2.world import object_topics

    link = Link(cfg)
    c, t = link.codec, cfg.topic
    last: dict[str, float] = {}
    lock = threading.Lock()

    def show(topic: str, direction: str, text: str) -> None:
        now = time.monotonic()
        with lock:
            if now - last.get(topic, -1e9) < min_interval_s:
                return
            last[topic] = now
        say(f"{direction} {topic}: {text}")

    subs = [(t("joint_states"), JOINT_STATE, c.read_joint_state, "<-", lambda v: f"q {_fmt(v[0])}")]
    for style, typ, dec, fmt in (
        ("position", FLOAT64_ARRAY, c.read_position, lambda q: f"q {_fmt(q)}"),
        ("trajectory", TRAJECTORY, c.read_trajectory, lambda v: f"q {_fmt(v[0])} in {v[1] * 1e3:.1f} ms"),
        ("twist", TWIST, c.read_twist, lambda v: f"linear {_fmt(v.linear)} angular {_fmt(v.angular)}"),
    ):
        if t(style):
            subs.append((t(style), typ, dec, "->", fmt))
    if t("tool"):
        subs.append((t("tool"), cfg.tool_type, c.read_tool, "->", lambda on: "on" if on else "off"))
    if t("contacts"):
        subs.append((t("contacts"), STRING, c.read_contacts, "<-", lambda v: ", ".join(map(" ".join, v)) or "none"))
    if scene is not None and t("objects"):
        for topic in object_topics(scene, cfg):
            subs.append((topic, POSE, c.read_pose, "<-", lambda p: f"at {_fmt(p)}"))
    for topic, typ, dec, direction, fmt in subs:
        key = link.subscribe(topic, typ, dec, lambda v, topic=topic, d=direction, f=fmt: show(topic, d, f(v)))
        say(f"listening: {topic} ({typ}) on key {key}")
    seen_rejects: dict[str, int] = {}
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end and not (stop is not None and stop.is_set()):
            time.sleep(min(0.2, max(0.0, end - time.monotonic())))
            st = link.stats()
            for topic, n in st["rejected"].items():
                if n != seen_rejects.get(topic):
                    seen_rejects[topic] = n
                    say(f"!! {topic}: {n} refused, last: {st['last_error'].get(topic)}")
    except KeyboardInterrupt:
        pass
    finally:
        st = link.stats()
        link.close()
    return st
