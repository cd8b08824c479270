"""Hand-stage speed: feature time per hand-frame, and replay throughput into the ring buffer.

    python bench/features.py [--quick]

Goals: <= 100 us per hand-frame for the full processed frame,
>= 10,000 frames/s replay into the buffer. The last line is JSON.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from benchlib import bench_parser, emit

from gesturefsm.hand.features import FeatureExtractor
from gesturefsm.hand.leapjs import load_leapjs
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.recording import ReplaySource, save_recording
from gesturefsm.hand.synthetic import SyntheticHand, Variability

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def best_of(fn, repeats=5):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> int:
    args = bench_parser(__doc__).parse_args()
    frames = list(SyntheticHand(variability=Variability(seed=1)))
    repeats = 1 if args.quick else 5
    if args.quick:
        frames = frames[:200]
    hand_frames = sum(len(f.hands) for f in frames)

    def features():
        fx = FeatureExtractor()
        for f in frames:
            fx.process(f)

    feat_s = best_of(features, repeats)
    us_per_frame = feat_s / hand_frames * 1e6

    with tempfile.TemporaryDirectory() as d:
        path = save_recording(Path(d) / "bench.npz", frames, rate_hz=100.0)

        def replay_frames():  # reading the file into frames, nothing else
            for _ in ReplaySource(path):
                pass

        def replay_full():
            pipe = HandPipeline()
            for _ in pipe.run(ReplaySource(path)):
                pass

        load_s = best_of(replay_frames, repeats)
        full_s = best_of(replay_full, repeats)

    real = sorted((DATA / "guinevere").glob("*/*.json"))[: 3 if args.quick else 40]
    real_frames = []
    for p in real:
        real_frames += load_leapjs(p)[0]

    def real_features():
        pipe = HandPipeline()
        for f in real_frames:
            pipe.step(f)

    real_s = best_of(real_features, min(3, repeats)) if real_frames else float("nan")

    figures = {
        "us_per_frame": round(us_per_frame, 1),
        "replay_frames_per_s": round(len(frames) / full_s),
        "replay_load_only_frames_per_s": round(len(frames) / load_s),
        "real_leapjs_us_per_frame": round(real_s / max(len(real_frames), 1) * 1e6, 1),  # incl. empty frames
        "frames": len(frames),
        "real_frames": len(real_frames),
    }
    print(f"features: {figures['us_per_frame']} us per hand-frame (synthetic, {hand_frames} hand-frames)")
    print(
        f"replay into the ring buffer (load + sanitize + features + buffer): "
        f"{figures['replay_frames_per_s']} frames/s; load only {figures['replay_load_only_frames_per_s']} frames/s"
    )
    print(f"real leapjs frames through the hand pipeline: {figures['real_leapjs_us_per_frame']} us per frame")
    emit(
        "features",
        figures,
        args,
        goals={"us_per_frame": "<= 100", "replay_frames_per_s": ">= 10000"},
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
