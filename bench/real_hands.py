"""Real hands: the rules on mmhgr, and the tasks with real recorded hands in the loop.

    python bench/real_hands.py [--operators 5] [--tasks pick_place,drawer] [--users ...]
                               [--recognizers rules,learned] [--work DIR] [--workers 2]
                               [--features pose_hand] [--seed0 0] [--quick]

1. Static rules (gestures/thesis.yaml, as shipped) on every shared mmhgr user, scored
   with examples/labels/mmhgr.yaml: accuracy, open_hand recall on open palms, false
   grab / pinch / point on poses mapped to none (per user too). How the shipped
   thresholds were chosen, and their leave-one-user-out figures: bench/rules_louo.py.
2. Pick/place and drawer, N seeded operators for every mmhgr user, the operators'
   poses shown with that user's recorded frames (examples/labels/mmhgr_hands.yaml):
   with the rules, and with a learned static model (GP, examples/labels/mmhgr.yaml
   classes, ``--features``: pose_hand by default) trained on the other users only:
   3 folds of 6 users, each user tried with the model of the fold that left them out;
   and (``calibrated``) with the rules calibrated to the person: thresholds chosen on the
   other 17 users (bench/rules_louo.py's procedure), then ``calibrate`` on 3 frames of each
   of the person's poses (frames 0, 4, 8 of 12); the operator then shows only the person's
   *other* frames, so the loop never sees a frame the calibration saw.
Success over all runs and per user, and the actions nobody asked for (attaches,
clicks, mode switches beyond the script's). The last line is JSON.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from benchlib import bench_parser, emit
from rules_louo import mmhgr_frames, mmhgr_indexed, predict, scores

from gesturefsm.hand.dataset import load_label_map, scan
from gesturefsm.recognize.rules.gestureset import load_gestures
from gesturefsm.runs.study import run_study

ROOT = Path(__file__).resolve().parents[1]
MMHGR = ROOT / ".." / "shared" / "data" / "mmhgr"
HANDS_LABELS = ROOT / "examples" / "labels" / "mmhgr_hands.yaml"
SCORE_LABELS = ROOT / "examples" / "labels" / "mmhgr.yaml"
FOLDS = 3


def rules_figures() -> dict:
    """The shipped rules on every frame of shared mmhgr (independent frames, right hand)."""
    gs = load_gestures()
    x, truth, labels, users = mmhgr_frames(load_label_map(SCORE_LABELS))
    pred = predict(gs.raw, x)
    out = scores(pred, truth, labels)
    out["per_user"] = {u: scores(pred[users == u], truth[users == u], labels[users == u]) for u in sorted(set(users))}
    return out


def fold_models(work: Path, users: list[str], features: str = "pose_v1", labels: Path = SCORE_LABELS) -> dict[str, str]:
    """user -> a GP on ``features`` trained without that user's fold (trains the folds it does not
    find in ``work``)."""
    models = {}
    for k in range(FOLDS):
        held = users[k::FOLDS]
        out = work / (
            f"gp_fold{k}"
            if features == "pose_v1" and labels == SCORE_LABELS
            else f"gp_{features}_{Path(labels).stem}_fold{k}"
        )
        if not (out / "card.json").exists():
            print(f"training the GP ({features}) without {','.join(held)} ...", file=sys.stderr)
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "gesturefsm.cli",
                    "train",
                    "static",
                    "--model",
                    "gp",
                    "--data",
                    str(MMHGR),
                    "--labels",
                    str(labels),
                    "--exclude-users",
                    ",".join(held),
                    "--features",
                    features,
                    "--out",
                    str(out),
                ],
                check=True,
                stdout=subprocess.DEVNULL,
            )
        card = json.loads((out / "card.json").read_text())
        assert card["feature_set"] == features
        assert not set(held) & set(card["training"]["users"]), "a fold model saw a user it is tried with"
        models.update({u: str(out) for u in held})
    return models


def calibrated_files(work: Path, users: list[str]) -> tuple[dict[str, str], Path]:
    """user -> the rules calibrated to that user (from thresholds chosen without them), and a
    copy of mmhgr holding only the frames no calibration saw (the operator's hands)."""
    import yaml

    from gesturefsm.learn.calibrate import calibrate, choose_thresholds, synthetic_guard
    from gesturefsm.yamlio import strip_lines

    out, hands = work / "calibrated", work / "hands_not_calibrated_on"
    files = {u: out / f"{u}.yaml" for u in users}
    if not all(f.exists() for f in files.values()):
        raw = load_gestures().raw
        x, truth, _, who, index = mmhgr_indexed(load_label_map(SCORE_LABELS))
        seen = index % 4 == 0  # frames 0, 4, 8 of each recording: the calibration's
        guard = synthetic_guard()
        out.mkdir(parents=True, exist_ok=True)
        for u in users:
            print(f"calibrating the rules to {u} ...", file=sys.stderr)
            mine = who == u
            base = choose_thresholds(raw, x[~mine], truth[~mine], guard).raw
            tuned = calibrate(base, x[mine & seen], truth[mine & seen], guard)
            files[u].write_text(yaml.safe_dump(strip_lines(tuned.raw), sort_keys=False))
    for u in users:
        for f in sorted((MMHGR / u).glob("*.json")):
            dest = hands / u / f.name
            if not dest.exists():
                doc = json.loads(f.read_text())
                doc["data"] = [fr for i, fr in enumerate(doc["data"]) if i % 4 != 0]
                doc["frames"] = len(doc["data"])
                dest.parent.mkdir(parents=True, exist_ok=True)
                dest.write_text(json.dumps(doc))
    return {u: str(f) for u, f in files.items()}, hands


def main() -> int:
    ap = bench_parser(__doc__)
    ap.add_argument("--operators", type=int, default=5)
    ap.add_argument("--seed0", type=int, default=0, help="the first operator's seed (to add operators to a run)")
    ap.add_argument("--tasks", default="pick_place,drawer")
    ap.add_argument("--users", help="only these mmhgr users (comma-separated)")
    ap.add_argument("--recognizers", default="rules,learned,calibrated")
    ap.add_argument("--work", default="/tmp/gesturefsm-real-hands", help="where the fold models go")
    ap.add_argument("--workers", type=int, default=0)
    ap.add_argument(
        "--features",
        default="pose_hand",
        help="the learned model's pose feature set (pose_hand: blind to the palm's orientation)",
    )
    ap.add_argument(
        "--learned-labels",
        default=str(ROOT / "examples" / "labels" / "mmhgr_palm_free.yaml"),
        help="the label map the learned model is trained with",
    )
    args = ap.parse_args()
    if args.quick:  # one operator, one user, the rules, one task
        args.operators, args.users, args.recognizers, args.tasks = 1, "user_01", "rules", "pick_place"
    rules = rules_figures()
    print(
        f"rules on shared mmhgr ({len(rules['per_user'])} users): accuracy {rules['accuracy']:.1%}, open_hand "
        f"recall {rules['open_hand_recall']:.1%}, grab recall {rules['grab_recall']:.1%}, false grab "
        f"{rules['false_grab']:.1%} pinch {rules['false_pinch']:.1%} (on ok {rules['pinch_on_ok']:.1%}, "
        f"other none poses {rules['false_pinch_not_ok']:.1%}) point {rules['false_point']:.1%}",
        file=sys.stderr,
    )
    all_users = sorted({f.user for f in scan(MMHGR)})
    users = args.users.split(",") if args.users else all_users
    figures: dict = {
        "rules_accuracy": round(rules["accuracy"], 4),
        "open_hand_recall": round(rules["open_hand_recall"], 4),
        "grab_recall": round(rules["grab_recall"], 4),
        "false_fire_rate": {g: round(rules[f"false_{g}"], 4) for g in ("grab", "pinch", "point")},
        "false_pinch_on_ok": round(rules["pinch_on_ok"], 4),
        "false_pinch_other_none": round(rules["false_pinch_not_ok"], 4),
        "rules_per_user": {u: round(s["accuracy"], 4) for u, s in rules["per_user"].items()},
    }
    studies: dict = {}
    models = (
        fold_models(Path(args.work), all_users, args.features, Path(args.learned_labels))
        if "learned" in args.recognizers.split(",")
        else {}
    )
    figures["learned_features"] = args.features
    figures["learned_labels"] = Path(args.learned_labels).name
    figures["seeds"] = [args.seed0, args.seed0 + args.operators - 1]
    calibrated, calibrated_hands = (
        calibrated_files(Path(args.work), users) if "calibrated" in args.recognizers.split(",") else ({}, None)
    )
    for rec in args.recognizers.split(","):
        for task in args.tasks.split(","):
            out = run_study(
                ROOT / "examples" / f"{task}.yaml",
                args.operators,
                workers=args.workers,
                seed0=args.seed0,
                hands=str(calibrated_hands if rec == "calibrated" else MMHGR),
                hands_labels=str(HANDS_LABELS),
                hands_users=users,
                models={u: models[u] for u in users} if rec == "learned" else None,
                gestures=calibrated if rec == "calibrated" else None,
            )
            wrong_kinds: dict[str, int] = {}
            for r in out["operators"]:
                for k, v in r["wrong_action_kinds"].items():
                    wrong_kinds[k] = wrong_kinds.get(k, 0) + v
            studies[f"{task}_{rec}"] = {
                "success_rate": round(out["success_rate"], 4),
                "runs": len(out["operators"]),
                "wrong_actions": out["wrong_actions"],
                "wrong_action_kinds": wrong_kinds,
                "task_s_mean": round(out["task_s_mean"], 2) if out["task_s_mean"] else None,
                "per_hands": {u: round(h["success_rate"], 3) for u, h in out["per_hands"].items()},
                "failed": sorted({c for r in out["operators"] for c in r["failed"]}),
                "runs_not_clean": [  # failed, or an action nobody asked for: who, which seed, what happened
                    {"hands": r["hands"], "seed": r["operator"], "success": r["success"], "log": r["action_log"]}
                    for r in out["operators"]
                    if not r["success"] or r["wrong_actions"]
                ],
                "wall_s": out["wall_s"],
            }
            print(
                f"{task:10s} {rec:7s}: success {out['success_rate']:.1%} of {len(out['operators'])} runs, wrong "
                f"actions {out['wrong_actions']} {wrong_kinds}; per user "
                + " ".join(f"{u[-2:]}:{h['success_rate']:.0%}" for u, h in out["per_hands"].items()),
                file=sys.stderr,
            )
    if studies:
        rates = [s["success_rate"] * s["runs"] for s in studies.values()]
        figures["success_rate"] = round(sum(rates) / sum(s["runs"] for s in studies.values()), 4)
        per: dict[str, list] = {}
        for s in studies.values():
            for u, v in s["per_hands"].items():
                per.setdefault(u, []).append(v)
        figures["per_hands"] = {u: round(float(np.mean(v)), 3) for u, v in per.items()}
        figures["studies"] = studies
    emit(
        "real_hands",
        figures,
        args,
        goals={"success_rate": ">= 0.95", "rules_accuracy": ">= 0.90", "open_hand_recall": ">= 0.95"},
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
