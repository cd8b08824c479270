"""Deterministic recognizer: speed, synthetic accuracy, false fires, and real data by user folds.

    python bench/gestures.py [--seeds N] [--quick]

Goals: >= 98% static frame accuracy once held and >= 95% dynamic
detection on synthetic performances, <= 1 false fire per minute of ordinary
motion, >= 1,000 frames/s for the whole set; on shared/data/mmhgr, above 90% on
users the thresholds were not tuned on. The last line is JSON.
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from pathlib import Path

from benchlib import bench_parser, emit

from gesturefsm.hand.dataset import load_label_map, scan
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.synthetic import DYNAMIC_NAMES, SyntheticHand, Variability, wander_script
from gesturefsm.recognize.rules.deterministic import DeterministicRecognizer
from gesturefsm.learn.evaluate import evaluate_deterministic, prepare
from gesturefsm.recognize.rules.gestureset import load_gestures, parse_gestures
from gesturefsm.learn.tune import tune

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data"


def synthetic(gs, seeds):
    static = {g.name for g in gs.static}
    total = right = judged = judged_right = 0
    hits = wrong = 0
    rec_s = frames = 0
    for seed in range(seeds):
        steps = list(HandPipeline().run(SyntheticHand(variability=Variability(seed=seed))))
        pipe = HandPipeline()
        rec = DeterministicRecognizer(gs)
        t0 = time.perf_counter()
        results = []
        for step in steps:
            pipe.memory.add(step.processed)
            results.append(rec.update(step.frame.timestamp, step.processed, pipe.memory).get("right"))
        rec_s += time.perf_counter() - t0
        frames += len(steps)
        for step, r in zip(steps, results):
            label = step.frame.label
            if r is None:
                continue
            if label in static:
                total += 1
                right += r.top == label
                if r.top != "unknown":
                    judged += 1
                    judged_right += r.top == label
            for name in r.fired:
                hits += name == label
                wrong += name != label
    return {
        "static_accuracy": right / total,
        "static_accuracy_judged": judged_right / judged,
        "dynamic_detection": hits / (seeds * len(DYNAMIC_NAMES)),
        "dynamic_wrong_fires": wrong,
        "frames_per_s": frames / rec_s,
        "us_per_frame": rec_s / frames * 1e6,
    }


def false_fires(gs, seeds, seconds=60.0):
    fires, minutes = Counter(), 0.0
    for seed in range(seeds):
        src = SyntheticHand(wander_script(seed, seconds), Variability(seed=seed))
        minutes += src.duration / 60
        pipe, rec = HandPipeline(), DeterministicRecognizer(gs)
        for step in pipe.run(src):
            for r in rec.update(step.frame.timestamp, step.processed, pipe.memory).values():
                fires.update(r.fired)
    return sum(fires.values()) / minutes, dict(fires), minutes


def mmhgr_folds(gs, folds=3):
    files = scan(DATA / "mmhgr")
    data = prepare(files, load_label_map(ROOT / "examples" / "labels" / "mmhgr.yaml"), set(gs.names))
    users = sorted({d.file.user for d in data})
    out = []
    for k in range(folds):
        test_users = set(users[k::folds])
        train = [d for d in data if d.file.user not in test_users]
        test = [d for d in data if d.file.user in test_users]
        result = tune(gs, train)
        tuned = parse_gestures(result.raw, gs.path)
        out.append(
            {
                "test_users": sorted(test_users),
                "untuned": evaluate_deterministic(gs, test).accuracy,
                "tuned": evaluate_deterministic(tuned, test).accuracy,
                "tuned_on_train": result.after,
            }
        )
    return out


def main() -> int:
    ap = bench_parser(__doc__)
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()
    if args.quick:
        args.seeds = 1
    gs = load_gestures()
    syn = synthetic(gs, args.seeds)
    rate, fires, minutes = false_fires(gs, args.seeds, 5.0 if args.quick else 60.0)
    print(
        f"synthetic ({args.seeds} seeded people): static {syn['static_accuracy']:.1%} of held frames "
        f"({syn['static_accuracy_judged']:.1%} of frames not abstained), dynamic detected "
        f"{syn['dynamic_detection']:.1%}, wrong fires {syn['dynamic_wrong_fires']}"
    )
    print(f"ordinary motion: {rate:.2f} false fires per minute over {minutes:.1f} min {fires}")
    print(f"speed: {syn['frames_per_s']:.0f} frames/s ({syn['us_per_frame']:.0f} us per frame, whole set)")
    figures = {
        "static_accuracy": round(syn["static_accuracy"], 4),
        "static_accuracy_judged": round(syn["static_accuracy_judged"], 4),
        "dynamic_detection": round(syn["dynamic_detection"], 4),
        "false_fires_per_min": round(rate, 3),
        "frames_per_s": round(syn["frames_per_s"]),
        "us_per_frame": round(syn["us_per_frame"], 1),
    }
    if (DATA / "mmhgr").is_dir() and not args.quick:  # tuning on 12 users takes minutes
        folds = mmhgr_folds(gs)
        for f in folds:
            print(
                f"mmhgr, test users {','.join(u[-2:] for u in f['test_users'])}: untuned {f['untuned']:.1%}, "
                f"tuned on the other 12 {f['tuned']:.1%}"
            )
        figures["mmhgr_untuned_accuracy"] = round(sum(f["untuned"] for f in folds) / len(folds), 4)
        figures["mmhgr_tuned_heldout_accuracy"] = round(sum(f["tuned"] for f in folds) / len(folds), 4)
    emit(
        "gestures",
        figures,
        args,
        goals={
            "static_accuracy": ">= 0.98",
            "dynamic_detection": ">= 0.95",
            "false_fires_per_min": "<= 1",
            "frames_per_s": ">= 1000",
            "mmhgr_tuned_heldout_accuracy": ">= 0.90",
        },
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
