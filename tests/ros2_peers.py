"""Helpers for the ROS 2 bridge tests: real Zenoh peers on loopback, waited on by condition."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def endpoint(port: int) -> str:
    return f"tcp/127.0.0.1:{port}"


def start_sim_robot(
    port: int,
    scene: str = "scenes/pick_place.yaml",
    log: Path | None = None,
    config: str | None = None,
    arm: str | None = None,
) -> subprocess.Popen:
    """``gesturefsm sim-robot --ros2`` in its own process, listening on ``port`` (serving ``arm``)."""
    cmd = [
        sys.executable,
        "-m",
        "gesturefsm.cli",
        "sim-robot",
        "--ros2",
        "--scene",
        str(ROOT / scene),
        "--endpoint",
        endpoint(port),
    ]
    if config:
        cmd += ["--config", config]
    if arm:
        cmd += ["--arm", arm]
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = open(log, "w") if log else subprocess.DEVNULL
    return subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=out)


def config(**kw):
    """A ROS 2 configuration on a free loopback port, patient with a slow machine, with ``kw`` set."""
    from gesturefsm.robot.ros2.config import parse_config

    return parse_config({"endpoint": endpoint(free_port()), "connect_timeout_s": 60.0, **kw}, "test")


def wait_for(cond, timeout: float = 60.0, what: str = "condition", poll: float = 0.01) -> None:
    """Until ``cond()`` holds (the machine is shared and slow: generous bounds, never a rate)."""
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(poll)


class Stranger:
    """A Zenoh peer that connects to a robot's endpoint as anyone could (peer mode, retrying
    for ever, without our credentials): it counts the joint states it hears and can publish
    position commands."""

    def __init__(self, cfg):
        import json

        import zenoh

        from gesturefsm.robot.ros2.link import session_config
        from gesturefsm.robot.ros2.messages import FLOAT64_ARRAY, JOINT_STATE, Codec

        c = session_config(cfg, listen=False)
        c.insert_json5("mode", '"peer"')
        c.insert_json5("listen/endpoints", json.dumps(["tcp/127.0.0.1:0"]))
        c.insert_json5("connect/timeout_ms", "-1")
        c.insert_json5("connect/exit_on_failure", "false")
        self.codec = Codec(cfg)
        self.session = zenoh.open(c)
        self.heard = 0

        def count(_sample) -> None:
            self.heard += 1

        key = self.codec.key(cfg.topic("joint_states"), JOINT_STATE, subscribe=True)
        self._sub = self.session.declare_subscriber(key, count)
        self._pub = self.session.declare_publisher(self.codec.key(cfg.topic("position"), FLOAT64_ARRAY))

    def command(self, q) -> None:
        """Publish one position command straight to the arm's controller topic."""
        self._pub.put(self.codec.position(q))

    def close(self) -> None:
        self.session.close()


class FarSide:
    """A sim-robot serving in a thread of this process (its Zenoh session is its own)."""

    def __init__(self, cfg, scene, record: bool = False):
        from gesturefsm.robot.ros2.simrobot import SimRobot

        self.robot = SimRobot(scene, cfg, record=record).start()

    def close(self) -> None:
        self.robot.shutdown()
