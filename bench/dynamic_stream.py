"""Spotting dynamic gestures in a continuous stream.

    python bench/dynamic_stream.py [--gestures 40] [--seed 0] [--quick]

A knn/DTW model is trained on the synthetic hand's 10 dynamic gestures performed by
6 seeded people (3 repetitions, windows cut by the spotter's own segmenter), then
a different seeded person performs a long stream: ordinary motion (moves about the
workspace, pose changes, rests; 4-8 s) with a gesture after each stretch. Reported:
detection rate, false detections per minute, onset-to-event and end-to-event
latency, and the spotter's cost per frame. ``--quick``: 2 people, 1 repetition, 3
gestures in the stream. The last line is JSON; bench/results/dynamic_stream.json keeps it.
"""

import time

from benchlib import bench_parser, emit

from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.synthetic import DYNAMIC_NAMES, SyntheticHand, Variability, mixed_script
from gesturefsm.recognize.dynamic import model as dynamicmodel
from gesturefsm.recognize.dynamic.data import synthetic_dynamic
from gesturefsm.recognize.dynamic.spotter import DynamicSpotter
from gesturefsm.recognize.dynamic.streameval import gesture_spans, score_stream


def main():
    ap = bench_parser(__doc__)
    ap.add_argument("--gestures", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    t0 = time.perf_counter()
    users, reps = (2, 1) if args.quick else (6, 3)
    if args.quick:
        args.gestures = 3
    data = synthetic_dynamic(users=users, reps=reps, seed=args.seed)
    model = dynamicmodel.train(data.tracks, data.labels, data.users)
    print(
        f"trained on {len(data.tracks)} synthetic recordings ({len(data.skipped)} without a motion segment) "
        f"in {time.perf_counter() - t0:.1f} s; held-out users {model.card['calibration']['heldout_accuracy']:.1%}"
    )
    frames = list(SyntheticHand(mixed_script(args.seed + 1, args.gestures), Variability(seed=args.seed + 777)))
    minutes = (frames[-1].timestamp - frames[0].timestamp) / 60
    spotter = DynamicSpotter(model)
    detections = []
    t1 = time.perf_counter()
    n = 0
    for st in HandPipeline().run(frames):
        pf = st.processed.get("right")
        d = spotter.update(st.frame.timestamp, pf.hand if pf is not None else None)
        n += 1
        if d is not None:
            detections.append(d)
    us = (time.perf_counter() - t1) / n * 1e6
    sc = score_stream(gesture_spans(frames, DYNAMIC_NAMES), detections, minutes)
    print(
        f"{minutes:.1f} min stream, {sc.performed} gestures: detected {sc.detection_rate:.1%}, "
        f"{len(sc.false)} false ({sc.false_per_min:.2f}/min); segments classified {len(spotter.log)}, "
        f"of them unknown {sum(d.gesture == 'unknown' for d in spotter.log)}"
    )
    for m in sc.missed:
        print(f"  missed {m.gesture} at {m.start:.2f} s")
    for d in sc.false:
        print(f"  false {d.gesture} at {d.t:.2f} s (p {d.probability:.2f})")
    out = sc.as_dict()
    out["spotter_us_per_frame"] = round(us, 1)
    print(
        f"latency p50: {out['onset_to_event_s_p50']} s from onset, {out['end_to_event_s_p50']} s from the end; "
        f"{us:.0f} us per frame"
    )
    emit("dynamic_stream", out, args)


if __name__ == "__main__":
    main()
