"""The ``video`` and ``snapshot`` observers: the scene drawn offscreen as the run goes (a .gif
or .mp4 at ``fps`` frames a simulated second), or once at its end (a .png).

Options: ``fps`` (video only, default 10), ``width`` and ``height`` of the picture (default
480x360). Both need a backend with a scene to draw (the simulated robot); the pictures come
from :class:`gesturefsm.robot.render.Recorder`, which only reads the scene.
"""

from __future__ import annotations

from gesturefsm.observers import ObservedRun, ObserverKind, ObserverSpec


def _camera(spec: ObserverSpec):
    from gesturefsm.robot.render import SceneCamera

    size = {k: int(spec.options[k]) for k in ("width", "height") if k in spec.options}
    return SceneCamera(**size)


def _check(spec: ObserverSpec) -> None:
    from gesturefsm.robot.render import check_output

    check_output(spec.file, spec.where)


class SceneVideo:
    """Keeps a picture of the scene every ``1 / fps`` simulated seconds; writes them at the end."""

    def __init__(self, path: str, recorder):
        self.path, self.recorder = path, recorder

    def __call__(self, tick) -> None:
        """Keep a picture when one is due."""
        self.recorder(tick)

    def finish(self) -> str:
        """Write the pictures kept as the video."""
        self.recorder.finish()
        self.recorder.write_video(self.path)
        return f"wrote {self.path} ({len(self.recorder.frames)} frames)"


class SceneSnapshot:
    """The scene as it stands when the run is over, as a PNG."""

    def __init__(self, path: str, recorder):
        self.path, self.recorder = path, recorder

    def __call__(self, tick) -> None:
        """Nothing to keep before the end."""

    def finish(self) -> str | None:
        """Draw the scene and write it (None when there was no scene left to draw)."""
        from gesturefsm.robot.render import write_png

        self.recorder.finish()
        if self.recorder.last is None:
            return None
        write_png(self.recorder.last, self.path)
        return f"wrote {self.path}"


def _open_video(spec: ObserverSpec, run: ObservedRun) -> SceneVideo:
    from gesturefsm.robot.render import Recorder

    fps = float(spec.options.get("fps", 10.0))
    return SceneVideo(spec.file, Recorder(run.engine.robot, _camera(spec), fps=fps))


def _open_snapshot(spec: ObserverSpec, run: ObservedRun) -> SceneSnapshot:
    from gesturefsm.robot.render import Recorder

    return SceneSnapshot(spec.file, Recorder(run.engine.robot, _camera(spec), keep_all=False))


# the entry points gesturefsm.observers:video and :snapshot
VIDEO = ObserverKind(_open_video, _check)
SNAPSHOT = ObserverKind(_open_snapshot, _check)
