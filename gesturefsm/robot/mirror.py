"""A simulated scene's camera view, drawn in a process of its own from copies of its state.

pybullet holds the GIL while it renders (a 96x60 TinyRenderer frame blocks every other
Python thread for ~7 ms on a 2-core x86 machine), so a render thread would stall the 100 Hz
loop just as rendering in the loop would. The picture is drawn in a process of its own
instead, from a mirror of the scene in its own pybullet client: the loop only copies the
scene's state (joint angles, object poses and joints: a few pybullet getters on the loop's own
client, tens of microseconds) and hands it over without waiting. :meth:`Simulation.renderer
<gesturefsm.robot.sim.Simulation.renderer>` gives a :class:`SceneRenderer`; a backend without
a simulated scene has none. Nothing here moves the arm.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

SUPERSAMPLE = 2  # rendered at twice the requested pixels and averaged: edges without stair steps
# the whole arm and the table, a little closer than --video's camera: a terminal panel has few pixels
VIEW = {"target": (0.45, 0.0, 0.28), "distance_m": 1.4, "yaw_deg": 60.0, "pitch_deg": -30.0}


@dataclass
class SceneState:
    """What the picture needs of the scene at one instant (pybullet's xyzw quaternions)."""

    t: float
    q: np.ndarray  # the arm's joints (rad), then a gripper's fingers
    poses: dict[str, tuple] = field(default_factory=dict)  # object -> (xyz, xyzw)
    joints: dict[str, list] = field(default_factory=dict)  # object -> its joints' positions


@dataclass
class Picture:
    """One picture from the renderer process: the state's time, RGB pixels and the render's cost."""

    t: float
    image: np.ndarray  # (H, W, 3) uint8
    render_ms: float


def read_state(sim, t: float) -> SceneState:
    """The state of ``sim`` (a :class:`~gesturefsm.robot.sim.Simulation`) now; pybullet getters
    only, on the thread that owns its client."""
    p, c = sim.p, sim.cid
    q = np.array([s[0] for s in p.getJointStates(sim.robot, sim.drawn_joints, physicsClientId=c)])
    poses, joints = {}, {}
    for name, body in sim.bodies.items():
        poses[name] = p.getBasePositionAndOrientation(body, physicsClientId=c)
        n = p.getNumJoints(body, physicsClientId=c)
        if n:
            joints[name] = [s[0] for s in p.getJointStates(body, list(range(n)), physicsClientId=c)]
    return SceneState(t, q, poses, joints)


def apply_state(sim, state: SceneState) -> None:
    """Pose the mirror ``sim`` as ``state`` says (no physics step: a picture, not a simulation)."""
    p, c = sim.p, sim.cid
    for j, a in zip(sim.drawn_joints, state.q):
        p.resetJointState(sim.robot, j, float(a), physicsClientId=c)
    for name, (xyz, quat) in state.poses.items():
        body = sim.bodies.get(name)
        if body is not None:
            p.resetBasePositionAndOrientation(body, xyz, quat, physicsClientId=c)
            for j, a in enumerate(state.joints.get(name, ())):
                p.resetJointState(body, j, float(a), physicsClientId=c)


def downsample(image: np.ndarray, k: int) -> np.ndarray:
    """``(H, W, 3)`` -> ``(H // k, W // k, 3)``: each pixel the mean of a k x k block."""
    h, w = image.shape[0] // k * k, image.shape[1] // k * k
    blocks = image[:h, :w].reshape(h // k, k, w // k, k, 3).astype(np.float32)
    return blocks.mean(axis=(1, 3)).round().astype(np.uint8)


class SceneRenderer:
    """The camera view of a simulation's scene: :meth:`state` copies what the picture needs (on
    the loop's thread), :meth:`start` starts the process that draws it, :meth:`request` and
    :func:`read_picture` are what goes over its pipes."""

    def __init__(self, sim):
        self.sim = sim

    def state(self, t: float) -> SceneState:
        """A copy of the scene's state at time ``t`` (cheap: getters on the simulation's client)."""
        return read_state(self.sim, t)

    def start(self):
        """The renderer process (a :class:`subprocess.Popen` with stdin and stdout pipes)."""
        import os
        import subprocess
        import sys
        from pathlib import Path

        here = str(Path(__file__).resolve().parents[2])  # this copy of gesturefsm, whatever the path says
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [here, os.environ.get("PYTHONPATH")]))}
        return subprocess.Popen(
            [
                sys.executable,
                "-m",
                "gesturefsm.robot.mirror_process",
                str(self.sim.scene.path),
                self.sim.model.file or "",
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
        )

    @staticmethod
    def request(state: SceneState, size: tuple[int, int]) -> bytes:
        """One request line: draw ``state`` at ``size`` (columns, rows of two pixels each)."""
        poses = {k: [list(xyz), list(quat)] for k, (xyz, quat) in state.poses.items()}
        doc = {"t": state.t, "q": [float(a) for a in state.q], "poses": poses, "joints": state.joints}
        return (json.dumps({**doc, "size": list(size)}) + "\n").encode()


def read_picture(pipe) -> Picture | None:
    """The next picture on the renderer's stdout (a blocking read), or None once it has ended."""
    head = pipe.readline()
    if not head:
        return None
    h = json.loads(head)
    data = pipe.read(h["h"] * h["w"] * 3)
    return Picture(h["t"], np.frombuffer(data, np.uint8).reshape(h["h"], h["w"], 3), h["ms"])
