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
    port: int, scene: str = "scenes/pick_place.yaml", log: Path | None = None, config: str | None = None
) -> subprocess.Popen:
    """``gesturefsm sim-robot --ros2`` in its own process, listening on ``port``."""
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
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = open(log, "w") if log else subprocess.DEVNULL
    return subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=out)


def wait_for(cond, timeout: float = 60.0, what: str = "condition", poll: float = 0.01) -> None:
    """Until ``cond()`` holds (the machine is shared and slow: generous bounds, never a rate)."""
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(poll)
