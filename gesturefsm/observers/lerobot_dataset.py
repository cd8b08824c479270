"""The ``lerobot`` observer: each run one episode of a LeRobotDataset (format v3.0), appended to the
dataset in ``--lerobot DIR``, which LeRobot's own ``LeRobotDataset(repo_id, root=DIR)`` opens.

Every ``1 / fps`` simulated seconds it keeps one frame:

- ``observation.state``: the measured joints (rad) and the tool (1 on, 0 off);
- ``action``: the joints the controller commanded, within its limits, and the tool;
- ``observation.hand``: the operator's hand, 21 landmarks (m, the sensor's frame; zeros and
  ``observation.hand_seen`` 0 while no hand is seen), so a policy can be conditioned on it;
- ``observation.images.scene``: the scene drawn offscreen, encoded as it comes into an AV1 mp4
  (libsvtav1, yuv420p, a keyframe every 2 frames: LeRobot's own settings) by PyAV.

The task is the scenario's description. Each episode is a data file, a video file and an
episodes-metadata file of its own (``file-NNN`` its index), so appending never rewrites what is
there; ``meta/info.json`` and ``meta/stats.json`` are written last, atomically, so a run killed
mid-episode leaves the dataset as it was before it (the episode's files are temporary until then
and removed at the next run). A folder that holds a dataset of other features is refused, and
nothing in it changes. Needs the ``dataset`` extra (pyarrow, PyAV); never LeRobot itself.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from gesturefsm.errors import ConfigError
from gesturefsm.observers import ObservedRun, ObserverKind, ObserverSpec

CODEBASE_VERSION = "v3.0"
CHUNK_SIZE = 1000  # files a chunk folder holds, as LeRobot's writer
CAMERA = "observation.images.scene"
DEFAULT_FPS = 30.0
DEFAULT_SIZE = (320, 240)
QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)
TMP = ".gesturefsm-tmp"  # an episode's files until it is finished
PARTS = ".gesturefsm-parts"  # a study's runs' own datasets, until the study appends them


def _where(kind: str, index: int, key: str = "") -> str:
    chunk, file = divmod(index, CHUNK_SIZE)
    if kind == "video":
        return f"videos/{key}/chunk-{chunk:03d}/file-{file:03d}.mp4"
    return f"{kind}/chunk-{chunk:03d}/file-{file:03d}.parquet"


def features(arm, size: tuple[int, int], fps: float) -> dict:
    """The dataset's features for ``arm`` (an :class:`~gesturefsm.robot.model.ArmModel`): LeRobot's
    ``info.json`` form, LeRobot's five default features last."""
    names = [f"{j}.pos" for j in arm.joint_names] + ["tool.on"]
    w, h = size
    return {
        "observation.state": {"dtype": "float32", "shape": [len(names)], "names": names},
        "action": {"dtype": "float32", "shape": [len(names)], "names": names},
        "observation.hand": {"dtype": "float32", "shape": [63], "names": None},
        "observation.hand_seen": {"dtype": "float32", "shape": [1], "names": None},
        CAMERA: {
            "dtype": "video",
            "shape": [h, w, 3],
            "names": ["height", "width", "channels"],
            "info": {
                "video.height": h,
                "video.width": w,
                "video.codec": "av1",
                "video.pix_fmt": "yuv420p",
                "video.is_depth_map": False,
                "video.fps": fps,
                "video.channels": 3,
                "has_audio": False,
            },
        },
        "timestamp": {"dtype": "float32", "shape": [1], "names": None},
        "frame_index": {"dtype": "int64", "shape": [1], "names": None},
        "episode_index": {"dtype": "int64", "shape": [1], "names": None},
        "index": {"dtype": "int64", "shape": [1], "names": None},
        "task_index": {"dtype": "int64", "shape": [1], "names": None},
    }


def _stats(x: np.ndarray) -> dict:
    """LeRobot's statistics of a feature's values (rows, each a value)."""
    x = np.asarray(x, float).reshape(len(x), -1)
    q = np.quantile(x, QUANTILES, axis=0) if len(x) > 1 else np.repeat(x.mean(0, keepdims=True), len(QUANTILES), 0)
    out = {"min": x.min(0), "max": x.max(0), "mean": x.mean(0), "std": x.std(0), "count": np.array([len(x)])}
    out |= {f"q{round(p * 100):02d}": q[i] for i, p in enumerate(QUANTILES)}
    return {k: v.tolist() for k, v in out.items()}


def _merge(a: dict | None, b: dict) -> dict:
    """Two statistics of one feature as one: counts added, means and variances pooled; the
    quantiles weighted by count (as LeRobot aggregates episodes)."""
    if a is None:
        return b
    na, nb = a["count"][0], b["count"][0]
    n = na + nb
    ma, mb = np.array(a["mean"]), np.array(b["mean"])
    mean = (na * ma + nb * mb) / n
    var = (na * (np.array(a["std"]) ** 2 + (ma - mean) ** 2) + nb * (np.array(b["std"]) ** 2 + (mb - mean) ** 2)) / n
    out = {
        "min": np.minimum(a["min"], b["min"]).tolist(),
        "max": np.maximum(a["max"], b["max"]).tolist(),
        "mean": mean.tolist(),
        "std": np.sqrt(var).tolist(),
        "count": [n],
    }
    for key in a:
        if key.startswith("q"):
            out[key] = ((na * np.array(a[key]) + nb * np.array(b[key])) / n).tolist()
    return out


def _shape_image_stats(s: dict) -> dict:
    """A camera's per-channel statistics in LeRobot's (3, 1, 1) form."""
    return {k: (v if k == "count" else [[[c]] for c in v]) for k, v in s.items()}


class LeRobotEpisode:
    """One run as one episode of the dataset at ``root`` (see the module docstring)."""

    def __init__(self, root: str, run: ObservedRun, fps: float = DEFAULT_FPS, size=DEFAULT_SIZE, task: str = ""):
        import av  # the dataset extra, said before the run: see _check
        import pyarrow  # noqa: F401

        from gesturefsm.observers.rerun_recording import landmarks
        from gesturefsm.robot.render import SceneCamera

        self._av, self._landmarks = av, landmarks  # once here, not every frame

        engine = run.engine
        if engine is None or engine.robot.picture is None:
            raise ConfigError("a LeRobot episode needs the simulated robot, whose scene it draws", "--lerobot")
        self.root, self.fps, self.size = Path(root), float(fps), tuple(size)
        self.engine, self.task = engine, task or run.what
        self.features = features(engine.arm.model, self.size, self.fps)
        self.info = _open_dataset(self.root, self.features, self.fps, engine.arm.model.name)
        self.episode = self.info["total_episodes"]
        self.first_index = self.info["total_frames"]
        k = float(getattr(engine.scene, "scale", 1.0))  # the view fitted to the arm, as its scene is
        base = SceneCamera()
        self.picture = engine.robot.picture
        self.camera = SceneCamera(
            target=tuple(np.asarray(base.target) * k),
            distance_m=base.distance_m * k,
            width=self.size[0],
            height=self.size[1],
        )
        self.rows: dict[str, list] = {
            k: [] for k in ("observation.state", "action", "observation.hand", "observation.hand_seen")
        }
        self.times: list[float] = []
        self._next_t = 0.0
        self._pixels = np.zeros(3)  # per-channel sums of the frames kept, for the camera's statistics
        self._pixels2 = np.zeros(3)
        self._pmin, self._pmax = np.full(3, np.inf), np.full(3, -np.inf)
        tmp = self.root / TMP
        tmp.mkdir(parents=True, exist_ok=True)
        self._video_tmp = tmp / f"episode-{self.episode:06d}.mp4"
        self.result: dict | None = None  # the criteria at the end, when the run is a scenario's
        self._open_video()

    def judged(self, t: float, outcomes, final: bool = False) -> None:
        """The scenario's criteria, as judged: the last ones are the episode's success."""
        if final:
            self.result = {"success": all(o.ok for o in outcomes), "criteria": [o.as_dict() for o in outcomes]}

    def _open_video(self) -> None:
        import av
        from fractions import Fraction

        os.environ.setdefault("SVT_LOG", "1")  # SVT-AV1's own log: errors only (it warns of thread priorities)
        self._container = av.open(str(self._video_tmp), "w")
        stream = self._container.add_stream("libsvtav1", rate=Fraction(self.fps).limit_denominator(1000))
        stream.width, stream.height = self.size
        stream.pix_fmt = "yuv420p"
        stream.options = {"g": "2", "crf": "30", "preset": "12"}
        self._stream = stream

    def __call__(self, tick) -> None:
        """Keep a frame when one is due (every ``1 / fps`` simulated seconds)."""
        if tick.t + 1e-9 < self._next_t:
            return
        self._next_t += 1.0 / self.fps
        tool = 1.0 if getattr(self.engine.arm, "tool_on", False) else 0.0
        joints = tick.joints if tick.joints is not None else tick.q
        self.rows["observation.state"].append(np.append(np.asarray(joints, float), tool))
        self.rows["action"].append(np.append(np.asarray(tick.q, float), tool))
        hand = tick.hands.get("right") or next(iter(tick.hands.values()), None)
        if hand is not None:
            self.rows["observation.hand"].append(self._landmarks(hand).reshape(-1))
            self.rows["observation.hand_seen"].append([1.0])
        else:
            self.rows["observation.hand"].append(np.zeros(63))
            self.rows["observation.hand_seen"].append([0.0])
        image = self.picture(self.camera)
        px = image.reshape(-1, 3) / 255.0
        self._pixels += px.mean(0)
        self._pixels2 += (px**2).mean(0)
        self._pmin, self._pmax = np.minimum(self._pmin, px.min(0)), np.maximum(self._pmax, px.max(0))
        frame = self._av.VideoFrame.from_ndarray(np.ascontiguousarray(image[:, :, :3]), format="rgb24")
        frame.pts = len(self.times)
        for packet in self._stream.encode(frame):
            self._container.mux(packet)
        self.times.append(len(self.times) / self.fps)

    def finish(self) -> str:
        """Write the episode's data, video and metadata files, then the dataset's totals: the
        commit point (until then the dataset is as it was)."""
        for packet in self._stream.encode():
            self._container.mux(packet)
        self._container.close()
        n = len(self.times)
        if n == 0:
            self._video_tmp.unlink(missing_ok=True)
            return "lerobot: no frame was kept: no episode written"
        import pyarrow as pa

        ep, first = self.episode, self.first_index
        task_index = _task_index(self.root, self.task)
        columns = {k: np.asarray(v, np.float32) for k, v in self.rows.items()}
        columns["observation.hand_seen"] = columns["observation.hand_seen"].reshape(-1)
        table = {}
        for k in ("observation.state", "action", "observation.hand"):
            a = columns[k]
            table[k] = pa.FixedSizeListArray.from_arrays(pa.array(a.reshape(-1), pa.float32()), a.shape[1])
        table["observation.hand_seen"] = pa.array(columns["observation.hand_seen"], pa.float32())
        table["timestamp"] = pa.array(np.asarray(self.times, np.float32), pa.float32())
        table["frame_index"] = pa.array(np.arange(n), pa.int64())
        table["episode_index"] = pa.array(np.full(n, ep), pa.int64())
        table["index"] = pa.array(np.arange(first, first + n), pa.int64())
        table["task_index"] = pa.array(np.full(n, task_index), pa.int64())
        _write_parquet(self.root / _where("data", ep), pa.table(table))
        video = self.root / _where("video", ep, CAMERA)
        video.parent.mkdir(parents=True, exist_ok=True)
        os.replace(self._video_tmp, video)
        m = self._pixels / n
        pixel_stats = {
            "min": self._pmin.tolist(),
            "max": self._pmax.tolist(),
            "mean": m.tolist(),
            "std": np.sqrt(np.maximum(self._pixels2 / n - m**2, 0)).tolist(),
            "count": [n],
        } | {f"q{round(p * 100):02d}": m.tolist() for p in QUANTILES}
        stats = {k: _stats(v) for k, v in columns.items()}
        stats |= {
            "timestamp": _stats(np.asarray(self.times)),
            "frame_index": _stats(np.arange(n)),
            "episode_index": _stats(np.full(n, ep)),
            "index": _stats(np.arange(first, first + n)),
            "task_index": _stats(np.full(n, task_index)),
            CAMERA: _shape_image_stats(pixel_stats),
        }
        row = {
            "episode_index": [ep],
            "tasks": [[self.task]],
            "length": [n],
            "data/chunk_index": [ep // CHUNK_SIZE],
            "data/file_index": [ep % CHUNK_SIZE],
            "dataset_from_index": [first],
            "dataset_to_index": [first + n],
            f"videos/{CAMERA}/chunk_index": [ep // CHUNK_SIZE],
            f"videos/{CAMERA}/file_index": [ep % CHUNK_SIZE],
            f"videos/{CAMERA}/from_timestamp": [0.0],
            f"videos/{CAMERA}/to_timestamp": [n / self.fps],
            "meta/episodes/chunk_index": [ep // CHUNK_SIZE],
            "meta/episodes/file_index": [ep % CHUNK_SIZE],
        }
        if self.result is not None:  # the run's success and criteria, beside LeRobot's own columns
            row["gesturefsm/result"] = [json.dumps(self.result)]
        _write_parquet(self.root / _where("meta/episodes", ep), pa.table(row))
        old = _read_json(self.root / "meta" / "stats.json") or {}
        merged = {
            k: _merge(old.get(k) if k != CAMERA else _flat(old.get(k)), _flat(v) if k == CAMERA else v)
            for k, v in stats.items()
        }
        merged[CAMERA] = _shape_image_stats(merged[CAMERA])
        _write_json(self.root / "meta" / "stats.json", merged)
        info = dict(self.info)
        info["total_episodes"] = ep + 1
        info["total_frames"] = first + n
        info["total_tasks"] = max(info.get("total_tasks", 0), task_index + 1)
        info["splits"] = {"train": f"0:{ep + 1}"}
        _write_json(self.root / "meta" / "info.json", info)  # last: the episode is in the dataset now
        return f"wrote episode {ep} ({n} frames at {self.fps:g} fps) to the LeRobot dataset {self.root}"


def _flat(s: dict | None) -> dict | None:
    """A camera's (3, 1, 1) statistics as per-channel lists (None stays None)."""
    if s is None:
        return None
    return {k: (v if k == "count" else [c[0][0] for c in v]) for k, v in s.items()}


def _read_json(path: Path):
    return json.loads(path.read_text()) if path.is_file() else None


def _write_json(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=4, ensure_ascii=False))
    os.replace(tmp, path)


def _write_parquet(path: Path, table) -> None:
    import pyarrow.parquet as pq

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp, compression="snappy")  # whole and closed: a footer, as LeRobot needs
    os.replace(tmp, path)


def _task_index(root: Path, task: str) -> int:
    """``task``'s row in ``meta/tasks.parquet``, added if new (LeRobot reads it with pandas: the
    task strings are the table's index, in pandas' own metadata)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = root / "meta" / "tasks.parquet"
    tasks = pq.read_table(path).column("__index_level_0__").to_pylist() if path.is_file() else []
    if task in tasks:
        return tasks.index(task)
    tasks.append(task)
    table = pa.table({"task_index": pa.array(range(len(tasks)), pa.int64()), "__index_level_0__": pa.array(tasks)})
    pandas_meta = {
        "index_columns": ["__index_level_0__"],
        "column_indexes": [
            {
                "name": None,
                "field_name": None,
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": {"encoding": "UTF-8"},
            }
        ],
        "columns": [
            {
                "name": "task_index",
                "field_name": "task_index",
                "pandas_type": "int64",
                "numpy_type": "int64",
                "metadata": None,
            },
            {
                "name": None,
                "field_name": "__index_level_0__",
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": None,
            },
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": "2.2.3",
    }
    _write_parquet(path, table.replace_schema_metadata({"pandas": json.dumps(pandas_meta)}))
    return len(tasks) - 1


def _open_dataset(root: Path, feats: dict, fps: float, robot_type: str) -> dict:
    """The dataset's ``info.json`` at ``root`` (a new one when there is none); one of other
    features or another rate is refused, before anything is written."""
    info_path = root / "meta" / "info.json"
    info = _read_json(info_path)
    if info is None:
        if root.exists() and any(p.name not in (TMP, PARTS) for p in root.iterdir()):
            raise ConfigError(
                "holds files but no LeRobot dataset (meta/info.json): give a new or empty folder", str(root)
            )
        return {
            "codebase_version": CODEBASE_VERSION,
            "robot_type": robot_type,
            "total_episodes": 0,
            "total_frames": 0,
            "total_tasks": 0,
            "chunks_size": CHUNK_SIZE,
            "data_files_size_in_mb": 100,
            "video_files_size_in_mb": 200,
            "fps": fps,
            "splits": {},
            "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
            "video_path": "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4",
            "features": feats,
        }
    if info.get("codebase_version") != CODEBASE_VERSION:
        raise ConfigError(
            f"a LeRobot dataset of format {info.get('codebase_version')!r}, not {CODEBASE_VERSION}", str(info_path)
        )
    if info.get("fps") != fps:
        raise ConfigError(f"a dataset at {info.get('fps')} fps; this run records at {fps:g}", str(info_path))
    theirs = {
        k: (v.get("dtype"), list(v.get("shape", [])), v.get("names")) for k, v in info.get("features", {}).items()
    }
    ours = {k: (v["dtype"], v["shape"], v["names"]) for k, v in feats.items()}
    if theirs != ours:
        diff = sorted(set(theirs) ^ set(ours)) or sorted(k for k in ours if theirs.get(k) != ours[k])
        raise ConfigError(
            f"a dataset of other features ({', '.join(diff[:4])} differ): another arm or camera size; give another folder",
            str(info_path),
        )
    for stale in (root / TMP).glob("*") if (root / TMP).is_dir() else ():
        stale.unlink()  # an episode a killed run left unfinished: never in the dataset
    return info


def _check(spec: ObserverSpec) -> None:
    from gesturefsm.install import missing_module

    for module in ("pyarrow", "av"):
        try:
            __import__(module)
        except ImportError:
            raise ConfigError(missing_module(module) or f"this needs {module}", spec.where) from None
    p = Path(spec.file)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{spec.file} is a file; a LeRobot dataset is a folder", spec.where)


def _open(spec: ObserverSpec, run: ObservedRun) -> LeRobotEpisode:
    opts = spec.options
    return LeRobotEpisode(
        spec.file,
        run,
        fps=float(opts.get("fps", DEFAULT_FPS)),
        size=tuple(opts.get("size", DEFAULT_SIZE)),
        task=str(opts.get("task", "")),
    )


OBSERVER = ObserverKind(_open, _check)  # the entry point gesturefsm.observers:lerobot


def append_dataset(src: str | Path, dst: str | Path) -> int:
    """Append every episode of the dataset ``src`` to ``dst`` (made when missing), renumbered after
    ``dst``'s own, and return how many. How a study's workers write one dataset without racing:
    each writes a dataset of its own, and only this, in one process, writes ``dst``. A ``src``
    of other features is refused before anything of ``dst`` changes."""
    import shutil

    import pyarrow as pa
    import pyarrow.parquet as pq

    src, dst = Path(src), Path(dst)
    theirs = _read_json(src / "meta" / "info.json")
    if theirs is None:
        raise ConfigError("no LeRobot dataset here (meta/info.json)", str(src))
    info = _open_dataset(dst, theirs["features"], theirs["fps"], theirs.get("robot_type", ""))
    stats = _read_json(dst / "meta" / "stats.json") or {}
    added = _read_json(src / "meta" / "stats.json") or {}
    for k, v in added.items():
        image = k == CAMERA
        stats[k] = _merge(_flat(stats.get(k)) if image else stats.get(k), _flat(v) if image else v)
        if image:
            stats[k] = _shape_image_stats(stats[k])
    tasks = pq.read_table(src / "meta" / "tasks.parquet").column("__index_level_0__").to_pylist()
    n_eps = theirs["total_episodes"]
    for k in range(n_eps):
        ep, first = info["total_episodes"], info["total_frames"]
        meta = pq.read_table(src / _where("meta/episodes", k)).to_pylist()[0]
        data = pq.read_table(src / _where("data", k))
        n = data.num_rows
        task_index = _task_index(dst, tasks[data.column("task_index")[0].as_py()])
        data = data.set_column(
            data.schema.get_field_index("episode_index"), "episode_index", pa.array([ep] * n, pa.int64())
        )
        data = data.set_column(
            data.schema.get_field_index("index"), "index", pa.array(range(first, first + n), pa.int64())
        )
        data = data.set_column(
            data.schema.get_field_index("task_index"), "task_index", pa.array([task_index] * n, pa.int64())
        )
        _write_parquet(dst / _where("data", ep), data)
        video = dst / _where("video", ep, CAMERA)
        video.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src / _where("video", k, CAMERA), video)
        chunk, file = divmod(ep, CHUNK_SIZE)
        meta |= {
            "episode_index": ep,
            "data/chunk_index": chunk,
            "data/file_index": file,
            "dataset_from_index": first,
            "dataset_to_index": first + n,
            f"videos/{CAMERA}/chunk_index": chunk,
            f"videos/{CAMERA}/file_index": file,
            "meta/episodes/chunk_index": chunk,
            "meta/episodes/file_index": file,
        }
        _write_parquet(dst / _where("meta/episodes", ep), pa.Table.from_pylist([meta]))
        info["total_episodes"], info["total_frames"] = ep + 1, first + n
    _write_json(dst / "meta" / "stats.json", stats)
    info["total_tasks"] = len(pq.read_table(dst / "meta" / "tasks.parquet"))
    info["splits"] = {"train": f"0:{info['total_episodes']}"}
    _write_json(dst / "meta" / "info.json", info)  # last, as for one episode
    return n_eps


READER = """import json, sys
from lerobot.datasets.lerobot_dataset import LeRobotDataset
ds = LeRobotDataset("gesturefsm/check", root=sys.argv[1], video_backend="pyav")
items = [ds[i] for i in range(0, len(ds), int(sys.argv[2]))] + [ds[len(ds) - 1]]
print(json.dumps({"episodes": ds.num_episodes, "frames": len(ds), "read": len(items),
                  "image": list(items[0]["observation.images.scene"].shape), "task": items[0]["task"],
                  "state": list(items[0]["observation.state"].shape), "stats": sorted(ds.meta.stats or {})}))
"""


def read_with_lerobot(python: str, root: str | Path, every: int = 50) -> dict:
    """Open the dataset at ``root`` with LeRobot's own ``LeRobotDataset`` in the interpreter
    ``python`` (one with lerobot installed: its pins keep it in an environment of its own), read
    every ``every``-th frame and the last, and return what it found: ``episodes``, ``frames``,
    ``read``, the first item's ``image`` and ``state`` shapes and ``task``, the ``stats`` keys.
    LeRobot's failure is a :class:`~gesturefsm.errors.DataError` with its last line."""
    import subprocess

    from gesturefsm.errors import DataError

    r = subprocess.run(
        [python, "-c", READER, str(root), str(every)],
        capture_output=True,
        text=True,
        timeout=1800,
        env={**os.environ, "HF_HUB_OFFLINE": "1"},  # every file is here: never the Hub
    )
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or ["no output"])[-1]
        raise DataError(f"LeRobot could not read it: {last}", str(root))
    return json.loads(r.stdout.strip().splitlines()[-1])
