"""The camera path on a real video: speed per stage, and the jitter of a still hand.

    python bench/video.py [--video ../shared/data/video/hand.mp4] [--complexity 1] [--sizes 640,1280]

Per stage, ms a frame: decode (and scale), MediaPipe, the landmark mapping, the hand stage
(sanitizer, One Euro, features, buffer) and the rules, at each width (640x360, 1280x720).
End to end at 640x360 is the figure to hold at >= 30 frames/s.

Jitter: on frames where the palm is still (under 3 cm/s after a 0.5 s centred smoothing),
the RMS distance of the palm (what drives the robot) from that smoothed track, in mm, raw
and after each One Euro setting of a small grid. The cost of a setting is its lag: the RMS
distance from a short (0.17 s) centred smoothing while the palm moves (over 10 cm/s). The
camera sources' default (gesturefsm/hand/video.py CAMERA_FILTER) is the setting with the
least still-palm jitter among those within 25% of the best at following the moving palm.
(Raw camera depth jitters from frame to frame, so filtering brings the palm closer to
both references.)
Also: how straight the fingers of an open hand read with each landmark shape (image or
world), on the open-hand stretches.

The last line of stdout is JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gesturefsm.hand.camera import CameraConfig, landmarks_to_hand, side_of  # noqa: E402
from gesturefsm.hand.filters import HandFilter  # noqa: E402
from gesturefsm.hand.frame import Frame  # noqa: E402
from gesturefsm.hand.mediapipe_hands import open_detector  # noqa: E402
from gesturefsm.hand.pipeline import HandPipeline  # noqa: E402
from gesturefsm.hand.video import CAMERA_FILTER  # noqa: E402
from gesturefsm.recognize.rules.deterministic import DeterministicRecognizer  # noqa: E402
from gesturefsm.recognize.rules.gestureset import load_gestures  # noqa: E402

os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
import cv2  # noqa: E402

VIDEO = ROOT / ".." / "shared" / "data" / "video" / "hand.mp4"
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


def run_size(video: Path, width: int, complexity: int) -> tuple[dict, list]:
    """Every frame at ``width``: ms per stage, and the detections (for the jitter study)."""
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
    while True:
        c0 = clock()
        ok, img = cap.read()
        if not ok:
            break
        if img.shape[1] != width:
            img = cv2.resize(
                img, (width, int(round(img.shape[0] * width / img.shape[1]))), interpolation=cv2.INTER_AREA
            )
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
    warm = slice(5, None)  # the first frames build MediaPipe's graph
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
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--video", default=str(VIDEO))
    ap.add_argument("--complexity", type=int, default=1, choices=[0, 1])
    ap.add_argument("--sizes", default="640,1280", help="image widths to measure (16:9)")
    args = ap.parse_args()
    results, dets640 = {}, None
    for width in [int(w) for w in args.sizes.split(",")]:
        r, dets = run_size(Path(args.video), width, args.complexity)
        results[f"{width}x{width * 9 // 16}"] = r
        if dets640 is None:
            dets640 = dets
        print(
            f"{width}x{width * 9 // 16}: {r['ms_per_frame']:.1f} ms a frame ({r['fps']:.1f} frames/s, "
            f"p95 {r['p95_ms']:.1f} ms), hand in {r['hand_found_pct']}% of frames; per stage "
            + ", ".join(f"{k} {v:.2f}" for k, v in r["ms_per_stage"].items()),
            file=sys.stderr,
        )
    grid = [(mc, b) for mc in (0.3, 0.5, 1.0, 2.0, 4.0) for b in (0.5, 2.0, 5.0, 10.0, 20.0)]
    jit = jitter(dets640, 30.0, grid)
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
    first = next(iter(results.values()))
    default = next(
        r for r in jit["grid"] if (r["min_cutoff"], r["beta"]) == (CAMERA_FILTER.min_cutoff, CAMERA_FILTER.beta)
    )
    print(
        json.dumps(
            {
                "ms_per_frame": first["ms_per_frame"],
                "fps": first["fps"],
                "sizes": results,
                "complexity": args.complexity,
                "load_avg_1min": round(os.getloadavg()[0], 2),
                "jitter_still_raw_mm": jit["raw_still_mm"],
                "jitter_still_filtered_mm": default["still_mm"],
                "moving_raw_mm": jit["raw_moving_mm"],
                "moving_filtered_mm": default["moving_mm"],
                "jitter": jit,
                "shapes": sh,
            }
        )
    )


if __name__ == "__main__":
    main()
