"""The dashboard's robot view: the simulated scene drawn in the terminal with half blocks.

pybullet holds the GIL while it renders (a 96x60 TinyRenderer frame blocks every other
Python thread for ~7 ms on this CPU), so a render thread would stall the 100 Hz loop just
as rendering in the loop would. The picture is drawn in a process of its own instead, from
a mirror of the scene in its own pybullet client: the loop only copies the scene's state
(joint angles, object poses and joints: a few pybullet getters on the loop's own client, tens
of microseconds) a few times per simulated second and hands it over without waiting. The
dashboard takes the pictures as they come and draws each as ``▀`` cells, the upper pixel in
the foreground colour, the lower in the background. Nothing here moves the arm.
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass, field

import numpy as np

SUPERSAMPLE = 2  # rendered at twice the cells' pixels and averaged: edges without stair steps
# the whole arm and the table, a little closer than --video's camera: a panel has few pixels
VIEW = {"target": (0.45, 0.0, 0.28), "distance_m": 1.4, "yaw_deg": 60.0, "pitch_deg": -30.0}


@dataclass
class SceneState:
    """What the picture needs of the scene at one instant (pybullet's xyzw quaternions)."""

    t: float
    q: np.ndarray  # the arm's joint angles (rad)
    poses: dict[str, tuple] = field(default_factory=dict)  # object -> (xyz, xyzw)
    joints: dict[str, list] = field(default_factory=dict)  # object -> its joints' positions


def read_state(sim, t: float) -> SceneState:
    """The state of ``sim`` (a :class:`~gesturefsm.robot.sim.Simulation`) now; pybullet getters
    only, on the thread that owns its client."""
    p, c = sim.p, sim.cid
    q = np.array([s[0] for s in p.getJointStates(sim.robot, list(range(7)), physicsClientId=c)])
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
    for j, a in enumerate(state.q):
        p.resetJointState(sim.robot, j, float(a), physicsClientId=c)
    for name, (xyz, quat) in state.poses.items():
        body = sim.bodies.get(name)
        if body is not None:
            p.resetBasePositionAndOrientation(body, xyz, quat, physicsClientId=c)
            for j, a in enumerate(state.joints.get(name, ())):
                p.resetJointState(body, j, float(a), physicsClientId=c)


def _serve(scene_path: str) -> None:
    """The renderer process (``python -m gesturefsm.ui.robotview SCENE``): a mirror of the scene;
    for each request on stdin (the latest, when several wait) the picture of the state it
    carries, sized as it asks, on stdout as a JSON header line and the raw RGB bytes."""
    import os
    import select
    import sys

    out = os.fdopen(os.dup(1), "wb")  # pictures only: pybullet's own prints go nowhere
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    from gesturefsm.robot.render import SceneCamera
    from gesturefsm.robot.scene import load_scene
    from gesturefsm.robot.sim import Simulation

    sim = Simulation(load_scene(scene_path))
    inp = sys.stdin.buffer
    try:
        while True:
            line = inp.readline()
            while line and select.select([inp], [], [], 0)[0]:  # a newer request waits: take that
                line = inp.readline() or line
            if not line or not line.strip():
                return
            msg = json.loads(line)
            state = SceneState(
                msg["t"], np.array(msg["q"]), {k: tuple(v) for k, v in msg["poses"].items()}, msg["joints"]
            )
            cols, rows = msg["size"]
            apply_state(sim, state)
            camera = SceneCamera(**VIEW, width=cols * SUPERSAMPLE, height=2 * rows * SUPERSAMPLE)
            t0 = time.perf_counter()
            image = downsample(camera.image(sim), SUPERSAMPLE)
            ms = (time.perf_counter() - t0) * 1e3
            out.write(
                json.dumps({"t": state.t, "h": image.shape[0], "w": image.shape[1], "ms": ms}).encode()
                + b"\n"
                + image.tobytes()
            )
            out.flush()
    except (BrokenPipeError, KeyboardInterrupt):  # the dashboard went away
        return
    finally:
        sim.close()


def _request(state: SceneState, size: tuple[int, int]) -> bytes:
    poses = {k: [list(xyz), list(quat)] for k, (xyz, quat) in state.poses.items()}
    return (
        json.dumps(
            {"t": state.t, "q": [float(a) for a in state.q], "poses": poses, "joints": state.joints, "size": list(size)}
        )
        + "\n"
    ).encode()


def downsample(image: np.ndarray, k: int) -> np.ndarray:
    """``(H, W, 3)`` -> ``(H // k, W // k, 3)``: each pixel the mean of a k x k block."""
    h, w = image.shape[0] // k * k, image.shape[1] // k * k
    blocks = image[:h, :w].reshape(h // k, k, w // k, k, 3).astype(np.float32)
    return blocks.mean(axis=(1, 3)).round().astype(np.uint8)


def half_blocks(image: np.ndarray):
    """An RGB image ``(2R, C, 3)`` as rich Text of R lines of C ``▀`` cells."""
    from rich.color import Color
    from rich.style import Style
    from rich.text import Text

    out = Text(no_wrap=True, overflow="crop")
    rgb = [[tuple(px) for px in row] for row in image.tolist()]  # Python ints: rich takes them fast
    styles: dict = {}  # most cells repeat a colour pair (the background, the table)
    for r in range(0, len(rgb) - 1, 2):
        top, bottom = rgb[r], rgb[r + 1]
        run, style = 0, None
        for c in range(len(top)):
            s = styles.get((top[c], bottom[c]))
            if s is None:
                s = styles[top[c], bottom[c]] = Style(color=Color.from_rgb(*top[c]), bgcolor=Color.from_rgb(*bottom[c]))
            if s != style and run:
                out.append("▀" * run, style)
                run = 0
            style, run = s, run + 1
        if run:
            out.append("▀" * run, style)
        if r + 3 < len(rgb):
            out.append("\n")
    return out


class RobotView:
    """The scene's picture for the dashboard. :meth:`observe` is an engine observer (the loop's
    thread): it copies the state every ``1 / hz`` simulated seconds and sends it to the renderer
    when the renderer is free, else keeps it as the next to send. :meth:`poll` (the dashboard's
    thread) takes the pictures that came back."""

    def __init__(self, sim, scene, hz: float = 4.0, size: tuple[int, int] = (40, 12)):
        if not hasattr(sim, "cid"):
            raise ValueError("no simulated scene to draw (this robot backend has none)")
        self.sim, self.scene, self.period = sim, scene, 1.0 / hz
        self.size = size
        self.image: np.ndarray | None = None
        self.image_t: float | None = None
        self.render_ms: float | None = None
        self.frames = 0
        self._next = 0.0
        self._lock = threading.Lock()
        self._latest: SceneState | None = None  # copied, not yet sent
        self._sent: SceneState | None = None  # the last one sent
        self._busy = False
        self._shown = 0
        self._conn = self._proc = None

    def start(self) -> "RobotView":
        """Start the renderer process and the thread that reads its pictures."""
        import os
        import subprocess
        import sys
        from pathlib import Path

        here = str(Path(__file__).resolve().parents[2])  # this copy of gesturefsm, whatever the path says
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [here, os.environ.get("PYTHONPATH")]))}
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "gesturefsm.ui.robotview", str(self.scene.path)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
        )
        self._conn = self._proc.stdin
        threading.Thread(target=self._read, args=(self._proc.stdout,), daemon=True, name="robot-view").start()
        return self

    def _read(self, pipe) -> None:
        """The pictures as they come (a blocking read: no GIL held while waiting)."""
        while True:
            head = pipe.readline()
            if not head:
                self._conn = None
                return
            h = json.loads(head)
            data = pipe.read(h["h"] * h["w"] * 3)
            image = np.frombuffer(data, np.uint8).reshape(h["h"], h["w"], 3)
            with self._lock:
                self.image_t, self.image, self.render_ms = h["t"], image, h["ms"]
                self.frames += 1
                self._busy = False
                self._send()

    def observe(self, tick) -> None:
        """Engine observer: a copy of the scene's state, a few times per simulated second."""
        if tick.t + 1e-9 < self._next:
            return
        self._next = tick.t + self.period
        self._offer(read_state(self.sim, tick.t))

    def _offer(self, state: SceneState) -> None:
        with self._lock:
            self._latest = state
            if not self._busy:
                self._send()

    def _send(self) -> None:  # with the lock held
        state, self._latest = self._latest, None
        if state is None or self._conn is None:
            return
        try:
            self._conn.write(_request(state, self.size))
            self._conn.flush()
        except (OSError, ValueError):  # the renderer is gone: the panel says so
            self._conn = None
            return
        self._sent, self._busy = state, True

    def resize(self, cols: int, rows: int) -> None:
        """The panel's size in cells; a new size draws the last state again at that size."""
        cols, rows = max(int(cols), 4), max(int(rows), 2)
        if (cols, rows) == self.size:
            return
        with self._lock:
            self.size = (cols, rows)
            if self._latest is None and self._sent is not None:
                self._latest = self._sent
            if not self._busy:
                self._send()

    def poll(self) -> bool:
        """True when a picture came since the last call (the dashboard then redraws the panel)."""
        with self._lock:
            got, self._shown = self.frames != self._shown, self.frames
        return got

    @property
    def alive(self) -> bool:
        """The renderer process runs and its pipe is open."""
        return self._proc is not None and self._proc.poll() is None and self._conn is not None

    def caught_up(self) -> bool:
        """The picture shown is of the last state copied, at the panel's size (for tests)."""
        with self._lock:
            return (
                not self._busy
                and self._latest is None
                and self.image is not None
                and self.image.shape[1] == self.size[0]
                and self.image.shape[0] == 2 * self.size[1]
            )

    def text(self):
        """The picture as half-block Text (or a line saying why there is none yet)."""
        from rich.text import Text

        if self.image is None:
            return Text("drawing the scene..." if self.alive or self._proc is None else "the renderer stopped")
        return half_blocks(self.image)

    def close(self) -> None:
        """Stop the renderer."""
        with self._lock:
            conn, self._conn = self._conn, None
        if conn is not None:
            try:
                conn.close()  # end of input: the renderer returns
            except OSError:
                pass
        if self._proc is not None:
            try:
                self._proc.wait(timeout=5)
            except Exception:
                self._proc.kill()
                self._proc.wait()


if __name__ == "__main__":
    import sys

    _serve(sys.argv[1])
