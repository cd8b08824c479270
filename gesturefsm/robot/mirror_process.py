"""The process that draws a simulated scene's camera view (:class:`~gesturefsm.robot.mirror.SceneRenderer`
starts it): a mirror of the scene in a pybullet client of its own, posed from the states it is sent."""

from __future__ import annotations

import json
import time

import numpy as np

from gesturefsm.robot.mirror import SUPERSAMPLE, VIEW, SceneState, apply_state, downsample


def serve(scene_path: str, arm_file: str = "") -> None:
    """The renderer process (``python -m gesturefsm.robot.mirror_process SCENE [ARM_FILE]``): a
    mirror of the scene fitted to the arm (the default arm without one);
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

    from gesturefsm.robot.armfile import load_arm

    sim = Simulation(load_scene(scene_path, load_arm(arm_file) if arm_file else None))
    inp = sys.stdin.buffer
    try:
        while True:
            line = inp.readline()
            while line and select.select([inp], [], [], 0)[0]:  # a newer request waits: take that
                newer = inp.readline()
                if not newer:  # the end of input is readable too, for ever: the dashboard went away
                    return
                line = newer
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


if __name__ == "__main__":
    import sys

    serve(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else "")
