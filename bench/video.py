"""The camera path on a real video: the end-to-end rate beside the detector's own, the
latency from capture to the engine's tick, each stage's cost, and the jitter of a still hand.

    python bench/video.py [--quick] [--video ../shared/data/video/hand.mp4] [--complexity 1]
                          [--rounds 3] [--frames 300] [--sizes 640,1280]

Rate (640x360). ``mediapipe_fps``: the detector alone, on the same images decoded and
scaled beforehand, one after another. ``fps``: the whole camera path as the CLI runs it,
VideoSource (decoding and the landmark mapping in this thread, the detector in its own)
into the engine (hand stage, rules, machine, IK and the simulated arm), one engine tick per
frame, every frame in order. The two alternate for ``--rounds`` rounds on the first
``--frames`` frames, so both see the same load on a shared machine; the first 5 frames of
each pass (MediaPipe building its graph) are not timed. Goal: fps >= 0.95 x mediapipe_fps,
and >= 30 where the detector alone allows it. Results: bench/results/video.json (the full
model), video_complexity0.json (``--complexity 0``, the lite one).

Latency: from the image read (``capture_time``) to the end of the engine's tick for that
frame. ``latency_ms_*``: a camera, WebcamSource reading the video's frames as a camera
delivers them (at the file's rate, a read waiting for the next frame), the detector taking
the newest image and dropping stale ones (``camera_dropped``). ``paced_video_latency_ms_*``:
VideoSource with ``realtime``, every frame kept, so where the detector is slower than the
file a frame waits behind the two at the detector; ``flat_out_latency_ms_*``: the flat-out
pass, the same wait by design (two images are kept at the detector so it never idles).

Per stage, ms a frame, everything in line in one thread: decode (and scale), MediaPipe, the
landmark mapping, the hand stage (sanitizer, One Euro, features, buffer) and the rules, at
each width (640x360, 1280x720).

Jitter: on frames where the palm is still (under 3 cm/s after a 0.5 s centred smoothing),
the RMS distance of the palm (what drives the robot) from that smoothed track, in mm, raw
and after each One Euro setting of a small grid. The cost of a setting is its lag: the RMS
distance from a short (0.17 s) centred smoothing while the palm moves (over 10 cm/s). The
camera sources' default (gesturefsm/hand/video.py CAMERA_FILTER) is the setting with the
least still-palm jitter among those within 25% of the best at following the moving palm.
(Raw camera depth jitters from frame to frame, so filtering brings the palm closer to
both references.) Also: how straight the fingers of an open hand read with each landmark
shape (image or world), on the open-hand stretches.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
from benchlib import bench_parser, emit, require

require("mediapipe", "cv2")

from gesturefsm import shipped  # noqa: E402
from gesturefsm.hand.camera import CameraConfig, landmarks_to_hand, side_of  # noqa: E402
from gesturefsm.hand.filters import HandFilter  # noqa: E402
from gesturefsm.hand.frame import Frame  # noqa: E402
from gesturefsm.hand.mediapipe_hands import open_detector  # noqa: E402
from gesturefsm.hand.pipeline import HandPipeline  # noqa: E402
from gesturefsm.hand.video import CAMERA_FILTER, VideoSource, WebcamSource  # noqa: E402
from gesturefsm.machine.engine import Engine  # noqa: E402
from gesturefsm.pipeline import PipelineSpec, build_engine  # noqa: E402
from gesturefsm.recognize.rules.deterministic import DeterministicRecognizer  # noqa: E402
from gesturefsm.recognize.rules.gestureset import load_gestures  # noqa: E402

os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
import cv2  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
VIDEO = ROOT / ".." / "shared" / "data" / "video" / "hand.mp4"
WARM = 5  # frames MediaPipe spends building its graph: not timed
OPEN = [
    (0, 10),
    (40, 50),
    (82, 100),
    (132, 150),
    (190, 200),
    (232, 242),
    (290, 302),
    (340, 350),
    (390, 400),
    (432, 442),
    (480, 492),
    (532, 542),
    (582, 600),
]  # read off the video by eye (tests/test_camera_video.py)


def _scaled(img: np.ndarray, width: int) -> np.ndarray:
    if img.shape[1] == width:
        return img
    return cv2.resize(img, (width, int(round(img.shape[0] * width / img.shape[1]))), interpolation=cv2.INTER_AREA)


def rgb_images(video: Path, width: int, frames: int) -> list[np.ndarray]:
    """The first ``frames`` images of ``video``, scaled to ``width`` and in RGB, as the detector takes them."""
    cap = cv2.VideoCapture(str(video))
    out = []
    while len(out) < frames:
        ok, img = cap.read()
        if not ok:
            break
        out.append(cv2.cvtColor(_scaled(img, width), cv2.COLOR_BGR2RGB))
    cap.release()
    return out


def detector_alone(images: list[np.ndarray], complexity: int, rate_hz: float) -> float:
    """Frames a second of a fresh detector over ``images``, one after another."""
    det = open_detector(complexity=complexity)
    try:
        for n, rgb in enumerate(images[:WARM]):
            det.detect(rgb, int(n * 1000 / rate_hz))
        c0 = time.perf_counter()
        for n, rgb in enumerate(images[WARM:], WARM):
            det.detect(rgb, int(n * 1000 / rate_hz))
        return (len(images) - WARM) / (time.perf_counter() - c0)
    finally:
        det.close()


def _engine() -> Engine:
    return build_engine(PipelineSpec(scene=str(shipped.path("scenes/pick_place.yaml"))))


class PacedCamera:
    """The video's frames as a camera delivers them: at the file's rate, a read waiting for
    the next frame (what OpenCV gives WebcamSource; handed in as its ``capture_factory``)."""

    def __init__(self, video: Path):
        self.cap = cv2.VideoCapture(str(video))
        self.period = 1.0 / (self.cap.get(cv2.CAP_PROP_FPS) or 30.0)
        self.due = time.perf_counter()

    def isOpened(self) -> bool:
        """Whether the file opened."""
        return self.cap.isOpened()

    def set(self, *_) -> bool:
        """A camera's settings (its size): the file's are fixed."""
        return True

    def read(self):
        """The next frame, not before its time."""
        self.due += self.period
        time.sleep(max(0.0, self.due - time.perf_counter()))
        return self.cap.read()

    def release(self) -> None:
        """Close the file."""
        self.cap.release()


def end_to_end(video: Path, complexity: int, frames: int, realtime: bool, camera: bool = False) -> dict:
    """The camera path into the engine, one tick per frame: its rate (frames/s) and the
    latency from each image's capture to the end of its tick (ms). ``camera``: the video
    read as a live camera (:class:`PacedCamera`), else as a file."""
    engine = _engine()
    latency, hands = [], 0
    if camera:
        src = WebcamSource(0, width=640, complexity=complexity, capture_factory=lambda _: PacedCamera(video))
    else:
        src = VideoSource(video, width=640, complexity=complexity, realtime=realtime)
    with src:
        engine.use_filter(src.default_filter)
        for n, frame in enumerate(src):
            if n == WARM:
                c0 = time.perf_counter()
            engine.step(frame.timestamp, [frame])
            done = time.perf_counter()
            if n >= WARM:
                latency.append((done - src.capture_time(frame.id)) * 1e3)
                hands += bool(frame.hands)
            if frame.id + 1 >= frames:  # a camera drops images: count them, not the frames yielded
                break
        counts = src.counts.as_dict()
    engine.arm.close()
    return {
        "fps": (len(latency) - 1) / (done - c0) if len(latency) > 1 else float("nan"),
        "latency_ms_p50": float(np.percentile(latency, 50)),
        "latency_ms_p95": float(np.percentile(latency, 95)),
        "hand_found_pct": 100.0 * hands / max(len(latency), 1),
        "counts": counts,
    }


def run_size(video: Path, width: int, complexity: int, frames: int) -> tuple[dict, list]:
    """Every stage in line in one thread at ``width``: ms per stage, and the detections (for the jitter study)."""
    cap = cv2.VideoCapture(str(video))
    fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
    det = open_detector(complexity=complexity)
    cam = CameraConfig()
    pipe = HandPipeline(filter_factory=CAMERA_FILTER.factory())
    rec = DeterministicRecognizer(load_gestures())
    ms = {"decode": [], "mediapipe": [], "mapping": [], "hand_stage": [], "rules": []}
    dets = []
    n = 0
    clock = time.perf_counter
    while n < frames:
        c0 = clock()
        ok, img = cap.read()
        if not ok:
            break
        img = _scaled(img, width)
        rgb = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
        c1 = clock()
        found = det.detect(rgb, int(n * 1000 / fps))
        c2 = clock()
        h, w = img.shape[:2]
        hands = tuple(landmarks_to_hand(d, cam, w, h, 1) for d in found)
        c3 = clock()
        step = pipe.step(Frame(n / fps, hands, n))
        c4 = clock()
        if step is not None:
            rec.update(step.frame.timestamp, step.processed, pipe.memory)
        c5 = clock()
        for k, a, b in (
            ("decode", c0, c1),
            ("mediapipe", c1, c2),
            ("mapping", c2, c3),
            ("hand_stage", c3, c4),
            ("rules", c4, c5),
        ):
            ms[k].append((b - a) * 1e3)
        dets.append((found, w, h))
        n += 1
    det.close()
    cap.release()
    warm = slice(WARM, None)
    stage = {k: round(float(np.mean(v[warm])), 3) for k, v in ms.items()}
    total = np.sum([v[warm] for v in ms.values()], axis=0)
    out = {
        "frames": n,
        "ms_per_stage": stage,
        "ms_per_frame": round(float(np.mean(total)), 2),
        "p95_ms": round(float(np.percentile(total, 95)), 2),
        "fps": round(1e3 / float(np.mean(total)), 1),
        "hand_found_pct": round(100.0 * sum(bool(f) for f, _, _ in dets) / n, 1),
    }
    return out, dets


def _smooth(x: np.ndarray, k: int = 15) -> np.ndarray:
    """Centred moving average over k frames (0.5 s at 30 fps), edges by reflection."""
    pad = k // 2
    xp = np.concatenate((x[pad:0:-1], x, x[-2 : -pad - 2 : -1]))
    kern = np.ones(k) / k
    return np.stack([np.convolve(xp[:, j], kern, mode="valid") for j in range(x.shape[1])], axis=1)


def jitter(dets: list, fps: float, settings: list[tuple[float, float]]) -> dict:
    """Still-hand jitter and moving-hand error, raw and per One Euro setting (mm)."""
    cam = CameraConfig()
    hands = []
    for found, w, h in dets:
        right = [d for d in found if side_of(d, cam.mirrored) == "right"]
        hands.append(landmarks_to_hand(right[0], cam, w, h, 1) if right else None)
    keep = [i for i, h in enumerate(hands) if h is not None]
    # the palm drives the robot; the fingers of this video move while the palm stays put
    pts = np.array([hands[i].palm_position for i in keep])  # (n, 3)
    t = np.array(keep) / fps
    ref_still = _smooth(pts, 15)  # 0.5 s: what the hand did, without the jitter
    ref_moving = _smooth(pts, 5)  # 0.17 s: follows motion with little lag of its own
    speed = np.linalg.norm(np.gradient(ref_still, t, axis=0), axis=1)
    still = speed < 0.03
    moving = speed > 0.10

    def err(p: np.ndarray) -> tuple[float, float]:
        d_s = np.linalg.norm(p - ref_still, axis=1)
        d_m = np.linalg.norm(p - ref_moving, axis=1)
        return (float(np.sqrt((d_s[still] ** 2).mean()) * 1e3), float(np.sqrt((d_m[moving] ** 2).mean()) * 1e3))

    raw_still, raw_moving = err(pts)
    table = []
    for min_cutoff, beta in settings:
        filt = HandFilter(min_cutoff=min_cutoff, beta=beta)
        out = []
        for i, ti in zip(keep, t):
            hf = filt(hands[i], ti)
            out.append(hf.palm_position)
        s, m = err(np.array(out))
        table.append({"min_cutoff": min_cutoff, "beta": beta, "still_mm": round(s, 2), "moving_mm": round(m, 2)})
    least_lag = min(r["moving_mm"] for r in table)
    ok = [r for r in table if r["moving_mm"] <= 1.25 * least_lag]  # follows a moving palm nearly as well as any
    best = min(ok or table, key=lambda r: r["still_mm"])
    return {
        "still_frames": int(still.sum()),
        "moving_frames": int(moving.sum()),
        "raw_still_mm": round(raw_still, 2),
        "raw_moving_mm": round(raw_moving, 2),
        "grid": table,
        "best": best,
    }


def shapes(dets: list) -> dict:
    """Mean open/close of the five fingers on the open-hand stretches, for each landmark shape."""
    from gesturefsm.hand.features import FEATURE_INDEX, FeatureExtractor

    idx = [FEATURE_INDEX[f"oc.{f}"] for f in ("thumb", "index", "middle", "ring", "pinky")]
    frames = [i for a, b in OPEN for i in range(a, b + 1)]
    out = {}
    for shape in ("image", "world"):
        cam = CameraConfig(shape=shape)
        vals, lengths = [], []
        for i in frames:
            found, w, h = dets[i]
            right = [d for d in found if side_of(d, cam.mirrored) == "right"]
            if right:
                hand = landmarks_to_hand(right[0], cam, w, h, 1)
                vals.append(FeatureExtractor().process(Frame(0.0, (hand,), 0))["right"].values[idx])
        for found, w, h in dets:
            if found:
                j = landmarks_to_hand(found[0], cam, w, h, 1).joints[:, 1:]
                lengths.append(np.linalg.norm(np.diff(j, axis=1), axis=2).ravel())
        lengths = np.array(lengths)
        out[shape] = {
            "open_hand_oc_mean": [round(float(v), 3) for v in np.mean(vals, axis=0)],
            "bone_length_cv_median": round(float(np.median(lengths.std(0) / lengths.mean(0))), 3),
        }
    return out


def main() -> None:
    ap = bench_parser(__doc__)
    ap.add_argument("--video", default=str(VIDEO))
    ap.add_argument("--complexity", type=int, default=1, choices=[0, 1])
    ap.add_argument("--rounds", type=int, default=3, help="alternations of the detector alone and the whole path")
    ap.add_argument("--frames", type=int, default=300, help="frames of each rate and latency pass")
    ap.add_argument("--sizes", default="640,1280", help="image widths of the per-stage table (16:9)")
    args = ap.parse_args()
    video = Path(args.video)
    rounds, frames, sizes = args.rounds, args.frames, [int(w) for w in args.sizes.split(",")]
    if args.quick:
        rounds, frames, sizes = 1, 30, sizes[:1]
    rate_hz = cv2.VideoCapture(str(video)).get(cv2.CAP_PROP_FPS) or 30.0
    images = rgb_images(video, 640, frames)
    per_round = []
    for r in range(rounds):
        alone = detector_alone(images, args.complexity, rate_hz)
        piped = end_to_end(video, args.complexity, frames, realtime=False)
        per_round.append(
            {
                "mediapipe_fps": round(alone, 1),
                "fps": round(piped["fps"], 1),
                "ratio": round(piped["fps"] / alone, 3),
                "flat_out_latency_ms_p50": round(piped["latency_ms_p50"], 1),
                "flat_out_latency_ms_p95": round(piped["latency_ms_p95"], 1),
                "load_avg_1min": round(os.getloadavg()[0], 2),
            }
        )
        print(f"round {r + 1}: " + ", ".join(f"{k} {v}" for k, v in per_round[-1].items()), file=sys.stderr)
    paced = end_to_end(video, args.complexity, frames, realtime=True)
    live = end_to_end(video, args.complexity, frames, realtime=True, camera=True)
    for what, r in (("video paced", paced), ("camera", live)):
        print(
            f"{what} at {rate_hz:g} frames/s: {r['fps']:.1f} frames/s, capture to tick "
            f"p50 {r['latency_ms_p50']:.1f} ms, p95 {r['latency_ms_p95']:.1f} ms, images {r['counts']}",
            file=sys.stderr,
        )
    stages, dets640 = {}, None
    for width in sizes:
        r, dets = run_size(video, width, args.complexity, 10**9 if not args.quick else frames)
        stages[f"{width}x{width * 9 // 16}"] = r
        dets640 = dets if dets640 is None else dets640
        print(
            f"in line {width}x{width * 9 // 16}: {r['ms_per_frame']:.1f} ms a frame ({r['fps']:.1f} frames/s, "
            f"p95 {r['p95_ms']:.1f} ms), hand in {r['hand_found_pct']}% of frames; per stage "
            + ", ".join(f"{k} {v:.2f}" for k, v in r["ms_per_stage"].items()),
            file=sys.stderr,
        )

    def median(key: str) -> float:
        return round(float(np.median([r[key] for r in per_round])), 3)

    figures = {
        "fps": median("fps"),
        "mediapipe_fps": median("mediapipe_fps"),
        "fps_over_mediapipe_fps": median("ratio"),
        "latency_ms_p50": round(live["latency_ms_p50"], 1),
        "latency_ms_p95": round(live["latency_ms_p95"], 1),
        "camera_fps": round(live["fps"], 1),
        "camera_dropped": live["counts"]["dropped"],
        "camera_images": live["counts"]["captured"],
        "paced_video_latency_ms_p50": round(paced["latency_ms_p50"], 1),
        "paced_video_latency_ms_p95": round(paced["latency_ms_p95"], 1),
        "paced_video_fps": round(paced["fps"], 1),
        "flat_out_latency_ms_p50": median("flat_out_latency_ms_p50"),
        "flat_out_latency_ms_p95": median("flat_out_latency_ms_p95"),
        "in_line_fps": stages[next(iter(stages))]["fps"],
        "complexity": args.complexity,
        "frames_per_pass": frames,
        "rounds": per_round,
        "sizes": stages,
    }
    if not args.quick:  # the jitter study needs the whole video's still and moving stretches
        grid = [(mc, b) for mc in (0.3, 0.5, 1.0, 2.0, 4.0) for b in (0.5, 2.0, 5.0, 10.0, 20.0)]
        jit = jitter(dets640, rate_hz, grid)
        sh = shapes(dets640)
        print(
            f"still hand: {jit['still_frames']} frames, jitter {jit['raw_still_mm']} mm raw -> "
            f"{jit['best']['still_mm']} mm with one-euro min_cutoff={jit['best']['min_cutoff']}, "
            f"beta={jit['best']['beta']} (moving {jit['raw_moving_mm']} -> {jit['best']['moving_mm']} mm)",
            file=sys.stderr,
        )
        for k, v in sh.items():
            print(
                f"shape {k}: open-hand oc {v['open_hand_oc_mean']}, bone length CV {v['bone_length_cv_median']}",
                file=sys.stderr,
            )
        default = next(
            r for r in jit["grid"] if (r["min_cutoff"], r["beta"]) == (CAMERA_FILTER.min_cutoff, CAMERA_FILTER.beta)
        )
        figures |= {
            "jitter_still_raw_mm": jit["raw_still_mm"],
            "jitter_still_filtered_mm": default["still_mm"],
            "moving_raw_mm": jit["raw_moving_mm"],
            "moving_filtered_mm": default["moving_mm"],
            "jitter": jit,
            "shapes": sh,
        }
    goal_fps = 0.95 * figures["mediapipe_fps"]
    notes = {}
    if figures["fps"] < goal_fps:
        notes["fps"] = f"below 0.95 x the detector alone ({goal_fps:.1f}) in the median round"
    if figures["mediapipe_fps"] < 30:
        notes["mediapipe_fps"] = "the detector alone is under 30 frames/s here, so 30 end to end is out of reach"
    emit(
        "video" if args.complexity == 1 else f"video_complexity{args.complexity}",
        figures,
        args,
        goals={
            "fps": ">= 0.95 x mediapipe_fps, and >= 30 where mediapipe_fps allows",
            "fps_over_mediapipe_fps": ">= 0.95",
        },
        notes=notes,
    )


if __name__ == "__main__":
    main()
