"""Choosing the static rules' thresholds on real hands, leave one user out.

    python bench/rules_louo.py [--gestures gestures/thesis.yaml] [--passes 2] [--quick]

For each of the 18 shared mmhgr users in turn, the thresholds of the gesture file
(min_confidence, the open/touch latches, every ``when``) are chosen by coordinate
descent on the other 17 users and scored on the one left out. The objective is the
goals at once: frame accuracy with examples/labels/mmhgr.yaml, minus the
amount by which false grab / point (frames of poses mapped to none) exceed 1%,
open_hand recall on open palms (five, palm) falls short of 95% and grab recall on
fists short of 90% (no goal of its own, but a fist read as none drops the box). A candidate that
makes any of the synthetic hand's held poses worse than the file's (10 seeded
people; as a stream, so each latch is judged where its hysteresis could leave it)
is refused, so the synthetic figures do not pay for the real ones. The last fold-free line is the file chosen on all 18 users.

Pinch is not in the objective: mmhgr's ``ok`` is the thesis's pinch (the OK sign)
and the label map calls it none; we report pinch on ``ok`` apart from the other
none poses rather than teach the rules to miss a real OK sign.
The last line is JSON.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from benchlib import bench_parser, emit

from gesturefsm.hand.dataset import load_label_map, scan
from gesturefsm.learn.evaluate import prepare
from gesturefsm.learn.calibrate import choose_thresholds, predict, synthetic_guard
from gesturefsm.learn.calibrate import scores as rule_scores
from gesturefsm.recognize.rules.gestureset import load_gestures

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data"


def mmhgr_indexed(label_map: dict):
    """Every right-hand frame of shared mmhgr: features (N, F), truth, dataset label, user, and
    the frame's index in its recording."""
    files = scan(DATA / "mmhgr")
    data = prepare(files, {}, {f.label for f in files})
    rows, labels, users, index = [], [], [], []
    for d in data:
        for i, (_, processed, _, _) in enumerate(d.frames):
            pf = processed.get("right")
            if pf is not None:
                rows.append(pf.values)
                labels.append(d.file.label)
                users.append(d.file.user)
                index.append(i)
    labels = np.array(labels)
    truth = np.array([label_map.get(lab, lab) for lab in labels])
    return np.array(rows), truth, labels, np.array(users), np.array(index)


def mmhgr_frames(label_map: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(features (N, F), truth, dataset label, user) of every right-hand frame of shared mmhgr."""
    return mmhgr_indexed(label_map)[:4]


def scores(pred: np.ndarray, truth: np.ndarray, labels: np.ndarray) -> dict:
    """The issue's figures for one set of predictions (the library's, and pinch on mmhgr's ``ok``
    apart from the other none poses)."""
    s = rule_scores(pred, truth)
    none, ok = truth == "none", labels == "ok"
    out = {
        "accuracy": s["accuracy"],
        "open_hand_recall": s["recall_open_hand"],
        "unknown": s["unknown"],
        "grab_recall": s["recall_grab"],
    }
    for g in ("grab", "pinch", "point"):
        out[f"false_{g}"] = s[f"false_{g}"]
    out["false_pinch_not_ok"] = float((pred[none & ~ok] == "pinch").mean()) if (none & ~ok).any() else 0.0
    out["pinch_on_ok"] = float((pred[ok] == "pinch").mean()) if ok.any() else None
    return out


def choose(raw: dict, x, truth, syn_x, syn_truth, passes: int = 2) -> dict:
    """The thresholds chosen on (x, truth), refusing synthetic regressions (the library's search)."""
    return choose_thresholds(raw, x, truth, (syn_x, syn_truth), passes=passes).raw


def louo(raw: dict, x, truth, labels, users, syn_x, syn_truth, passes: int) -> dict:
    """Per held-out user: the untuned file's figures and those of thresholds chosen on the others."""
    pred_untuned = predict(raw, x)
    pred_chosen = np.empty_like(pred_untuned)
    for u in sorted(set(users)):
        test = users == u
        chosen = choose(raw, x[~test], truth[~test], syn_x, syn_truth, passes)
        pred_chosen[test] = predict(chosen, x[test])
        print(
            f"  {u}: untuned {(pred_untuned[test] == truth[test]).mean():.1%}, "
            f"chosen on the other users {(pred_chosen[test] == truth[test]).mean():.1%}",
            file=sys.stderr,
        )
    per_user = {
        u: {
            "untuned": round(float((pred_untuned[users == u] == truth[users == u]).mean()), 4),
            "chosen": round(float((pred_chosen[users == u] == truth[users == u]).mean()), 4),
        }
        for u in sorted(set(users))
    }
    return {
        "untuned": scores(pred_untuned, truth, labels),
        "louo": scores(pred_chosen, truth, labels),
        "per_user": per_user,
    }


def one_file(path: str, args, x, truth, labels, users, syn_x, syn_truth) -> dict:
    """Leave-one-user-out figures of one gesture file's structure, and its thresholds chosen on all."""
    gs = load_gestures(path)
    out: dict = {}
    print(path, file=sys.stderr)
    if not args.no_folds:
        out.update(louo(gs.raw, x, truth, labels, users, syn_x, syn_truth, args.passes))
        for k in ("untuned", "louo"):
            s = out[k]
            print(
                f"{k}: accuracy {s['accuracy']:.1%}, open_hand recall {s['open_hand_recall']:.1%}, grab recall "
                f"{s['grab_recall']:.1%}, false grab {s['false_grab']:.1%} point {s['false_point']:.1%} pinch "
                f"{s['false_pinch']:.1%} (not ok {s['false_pinch_not_ok']:.1%}), unknown {s['unknown']:.1%}",
                file=sys.stderr,
            )
    chosen = choose_thresholds(gs.raw, x, truth, (syn_x, syn_truth), passes=args.passes)
    changes = chosen.changes
    chosen = chosen.raw
    print(f"chosen on all 18 users: {changes}", file=sys.stderr)
    out["chosen_on_all"] = changes
    out["chosen_on_all_scores"] = scores(predict(chosen, x), truth, labels)
    if args.out:
        import yaml

        from gesturefsm.yamlio import strip_lines

        dest = Path(args.out) if len(args.gestures) == 1 else Path(args.out) / Path(path).name
        dest.write_text(yaml.safe_dump(strip_lines(chosen), sort_keys=False))
    return out


def main() -> int:
    ap = bench_parser(__doc__)
    ap.add_argument(
        "--gestures",
        nargs="+",
        default=[str(ROOT / "gestures" / "thesis.yaml")],
        help="gesture files (rule structures) to compare, each by leave one user out",
    )
    ap.add_argument("--passes", type=int, default=2)
    ap.add_argument("--no-folds", action="store_true", help="only choose on all 18 users")
    ap.add_argument(
        "--out",
        help="write the gesture file chosen on all 18 users here (YAML; a folder when several files are compared)",
    )
    args = ap.parse_args()
    if args.quick:
        args.no_folds, args.passes = True, 1
    label_map = load_label_map(ROOT / "examples" / "labels" / "mmhgr.yaml")
    x, truth, labels, users = mmhgr_frames(label_map)
    syn_x, syn_truth = synthetic_guard(1) if args.quick else synthetic_guard()
    out = {}
    for path in args.gestures:
        out[Path(path).name] = one_file(path, args, x, truth, labels, users, syn_x, syn_truth)
    goals = {f"{name}.louo.accuracy": ">= 0.90" for name in out}
    goals.update({f"{name}.louo.false_grab": "<= 0.01" for name in out})
    goals.update({f"{name}.louo.open_hand_recall": ">= 0.95" for name in out})
    emit("rules_louo", out, args, goals=goals)
    return 0


if __name__ == "__main__":
    sys.exit(main())
