"""Per-person calibration of the static rules from a few recorded frames.

    python bench/calibrate.py [--per-pose 3] [--reach 0.16] [--users ...] [--guard-seeds 10] [--quick]

For each shared mmhgr user in turn (examples/labels/mmhgr.yaml):
1. the thresholds are chosen on the *other* 17 users (bench/rules_louo.py's procedure, the
   library's ``choose_thresholds``), so the user is new to the rules;
2. that file is calibrated to the user (``calibrate``, as ``gesturefsm calibrate`` does)
   on ``--per-pose`` frames of each of their 16 poses (evenly spread through the
   recording: frames 0, 4, 8 of 12 with 3), as a person would record them on the
   dashboard's record page;
3. both files are scored on the user's *other* frames (9 a pose with 3).
The calibration frames come from the same recording as the frames scored, a few tenths of
a second apart: a person calibrating in one session and working in another would see less.
The last line is JSON.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from benchlib import bench_parser, emit
from rules_louo import mmhgr_indexed

from gesturefsm.hand.dataset import load_label_map
from gesturefsm.learn.calibrate import (
    CALIBRATION_REACH,
    calibrate,
    choose_thresholds,
    predict,
    scores,
    synthetic_guard,
)
from gesturefsm.recognize.rules.gestureset import load_gestures

ROOT = Path(__file__).resolve().parents[1]
LABELS = ROOT / "examples" / "labels" / "mmhgr.yaml"
FIGURES = ("accuracy", "recall_open_hand", "recall_grab", "false_grab", "false_point", "false_pinch")


def main() -> int:
    ap = bench_parser(__doc__)
    ap.add_argument("--per-pose", type=int, default=3, help="calibration frames a pose (of 12)")
    ap.add_argument("--reach", default=str(CALIBRATION_REACH), help="how far a threshold may move (comma list)")
    ap.add_argument("--users", help="only these users (comma-separated)")
    ap.add_argument("--guard-seeds", type=int, default=10, help="synthetic people in the guard (0: none)")
    ap.add_argument("--passes", type=int, default=2)
    args = ap.parse_args()
    if args.quick:
        args.users, args.guard_seeds, args.passes = "user_01", 0, 1
    wall0 = time.perf_counter()
    raw = load_gestures().raw
    x, truth, labels, users, index = mmhgr_indexed(load_label_map(LABELS))
    guard = synthetic_guard(args.guard_seeds) if args.guard_seeds else None
    every = max(1, 12 // args.per_pose)
    calib = (index % every == 0) & (index // every < args.per_pose)
    reaches = [float(r) for r in args.reach.split(",")]
    chosen = sorted(set(users)) if not args.users else args.users.split(",")
    preds: dict[str, dict[str, np.ndarray]] = {"louo": {}, **{f"calibrated_{r:g}": {} for r in reaches}}
    per_user: dict = {}
    for u in chosen:
        mine = users == u
        base = choose_thresholds(raw, x[~mine], truth[~mine], guard, passes=args.passes).raw
        test = mine & ~calib
        cal = mine & calib
        preds["louo"][u] = predict(base, x[test])
        row = {"louo": round(float((preds["louo"][u] == truth[test]).mean()), 4)}
        for r in reaches:
            tuned = calibrate(base, x[cal], truth[cal], guard, reach=r)
            p = predict(tuned.raw, x[test])
            preds[f"calibrated_{r:g}"][u] = p
            row[f"calibrated_{r:g}"] = round(float((p == truth[test]).mean()), 4)
            row[f"changes_{r:g}"] = len(tuned.changes)
        per_user[u] = row
        print(
            f"  {u}: " + ", ".join(f"{k} {v:.1%}" if "changes" not in k else f"{k} {v}" for k, v in row.items()),
            file=sys.stderr,
        )
    figures: dict = {"per_pose": args.per_pose, "users": len(chosen), "per_user": per_user}
    test_truth = {u: truth[(users == u) & ~calib] for u in chosen}
    for name, by_user in preds.items():
        p = np.concatenate([by_user[u] for u in chosen])
        t = np.concatenate([test_truth[u] for u in chosen])
        s = scores(p, t)
        figures[name] = {k: round(s[k], 4) for k in FIGURES if s.get(k) is not None}
        figures[name]["users_below_90"] = sum(per_user[u][name] < 0.9 for u in chosen)
        print(
            f"{name}: " + ", ".join(f"{k} {v:.1%}" for k, v in figures[name].items() if k != "users_below_90"),
            file=sys.stderr,
        )
    figures["wall_s"] = round(time.perf_counter() - wall0, 1)
    emit("calibrate", figures, args, goals={"calibrated_0.16.accuracy": ">= 0.90"})
    return 0


if __name__ == "__main__":
    sys.exit(main())
