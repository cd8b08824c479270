"""How far can any classifier get on mmhgr's skeleton, for users it never saw?

    python bench/static_ceiling.py [--folds 18] [--quick]

The goal is >= 97% on 16 poses of held-out users; our GP gets ~89%. This
bench asks whether that is the model or the data: it trains a spread of model
families, none of them ours, on the same held-out-user folds (leave-one-user-out
by default) and on two feature sets (the GP's pose_v1, and hand-frame features:
fingertips and bone directions in the hand's axes, palm axes), and reports

- each family's accuracy (the softmax regression is our torch one, the rest
  need scikit-learn, ``pip install -e '.[bench]'``; without it only the softmax
  regression runs, and the per-user-frames part is left out);
- the accuracy of the best family per user, and its most frequent confusions;
- the frames the tracker itself contradicts: palm / palm_u frames the Leap
  service reported with the four fingers folded (its ``extended`` flags), and
  up / down frames reported with all four extended, and how the best family does
  on them;
- (needs scikit-learn) the best family's accuracy when it is also given the first k
  frames of each pose of the held-out user (weighted 20x: a short per-user
  calibration session), on that user's other frames.

The last line is JSON.
"""

import json
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from benchlib import bench_parser, emit
from static_models import hand_frame, softmax_predict

from gesturefsm.hand.dataset import scan
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.recording import load_any
from gesturefsm.recognize.static.poseset import pose_features

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data" / "mmhgr"
PAIRS = {"palm": "down", "palm_u": "up", "down": "palm", "up": "palm_u"}  # differ by the four fingers alone


def load(side: str = "right"):
    """Processed rows, labels, users and the tracker's extended flags, frame by frame."""
    rows, labels, users, flags = [], [], [], []
    for f in scan(DATA):
        raw = json.loads(Path(f.path).read_text())["data"]
        frames, _ = load_any(f.path)
        pipe = HandPipeline()
        for i, fr in enumerate(frames):
            step = pipe.step(fr)
            if step is None or side not in step.processed:
                continue
            hands = [h for h in raw[i]["hands"] if h.get("type") == side]
            fingers = sorted(
                (p for p in raw[i]["pointables"] if hands and p["handId"] == hands[0]["id"]), key=lambda p: p["type"]
            )
            flags.append([bool(p["extended"]) for p in fingers] if len(fingers) == 5 else [None] * 5)
            rows.append(step.processed[side].values)
            labels.append(f.label)
            users.append(f.user)
    return np.array(rows), np.array(labels), np.array(users), np.array(flags, dtype=object)


def families(quick: bool) -> dict:
    """name -> fit_predict(x_train, y_train, x_test) -> labels."""
    out = {"softmax_regression": lambda x, y, xt: softmax_predict(x, list(y), xt)}  # ours, always there
    try:
        from sklearn.ensemble import ExtraTreesClassifier, HistGradientBoostingClassifier
        from sklearn.neighbors import KNeighborsClassifier
        from sklearn.neural_network import MLPClassifier
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler
    except ImportError:
        return out

    def sk(make):
        return lambda x, y, xt: make().fit(x, y).predict(xt)

    out["knn_15"] = sk(lambda: make_pipeline(StandardScaler(), KNeighborsClassifier(15)))
    if not quick:  # a smoke run keeps the two fast families
        out["svm_rbf"] = sk(_svm)
        out["extra_trees"] = sk(lambda: ExtraTreesClassifier(500, random_state=0))
        out["mlp_128"] = sk(
            lambda: make_pipeline(StandardScaler(), MLPClassifier((128,), alpha=1e-2, max_iter=800, random_state=0))
        )
        out["gradient_boosting"] = sk(lambda: HistGradientBoostingClassifier(max_iter=200, random_state=0))
    return out


def _svm():
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    return make_pipeline(StandardScaler(), SVC(C=3))


def predict_folds(fit_predict, x, y, users, folds):
    pred = np.empty(len(y), dtype=object)
    names = sorted(set(users))
    for k in range(folds):
        te = np.isin(users, names[k::folds])
        pred[te] = fit_predict(x[~te], y[~te], x[te])
    return pred


def with_user_frames(x, y, users, ks=(0, 1, 2, 3), weight: float = 20.0) -> dict:
    """Leave one user out, but the first k frames of each of that user's poses join the training set."""
    try:
        import sklearn  # noqa: F401
    except ImportError:
        return {}
    out = {}
    for k in ks:
        right = n = 0
        for u in sorted(set(users)):
            idx = np.flatnonzero(users == u)
            cal = np.zeros(len(y), bool)
            for label in set(y[idx]):
                cal[idx[y[idx] == label][:k]] = True
            train, test = (users != u) | cal, (users == u) & ~cal
            m = _svm().fit(x[train], y[train], svc__sample_weight=np.where(cal[train], weight, 1.0))
            right += int((m.predict(x[test]) == y[test]).sum())
            n += int(test.sum())
        out[f"k{k}"] = round(right / n, 4)
    return out


def main() -> int:
    ap = bench_parser(__doc__)
    ap.add_argument("--folds", type=int, default=18, help="folds of held-out users (18 = leave one user out)")
    args = ap.parse_args()
    if args.quick:
        args.folds = 3
    rows, y, users, flags = load()
    if args.quick:  # a fifth of the frames
        rows, y, users, flags = rows[::5], y[::5], users[::5], flags[::5]
    feats = {"pose_v1": pose_features(rows, "pose_v1"), "hand_frame": hand_frame(rows)}
    figures: dict = {"frames": int(len(y)), "users": len(set(users)), "folds": args.folds, "accuracy": {}}
    best = (0.0, None, None)
    for fam, fit_predict in families(args.quick).items():
        for fs, x in feats.items():
            t0 = time.perf_counter()
            pred = predict_folds(fit_predict, x, y, users, args.folds)
            acc = float(np.mean(pred == y))
            figures["accuracy"][f"{fam}/{fs}"] = round(acc, 4)
            print(f"{fam:20s} {fs:10s} accuracy {acc:.4f}  ({time.perf_counter() - t0:.0f} s)", flush=True)
            if acc > best[0]:
                best = (acc, f"{fam}/{fs}", pred)
    acc, name, pred = best
    ok = pred == y
    figures["best"] = {
        "model": name,
        "accuracy": round(acc, 4),
        "per_user": {str(u): round(float(ok[users == u].mean()), 3) for u in sorted(set(users))},
    }
    figures["best"]["confusions"] = [
        f"{t}->{p}: {n}" for (t, p), n in Counter((t, p) for t, p in zip(y, pred) if t != p).most_common(8)
    ]
    known = np.array([f[0] is not None for f in flags])
    four = np.array([f[1:] if f[0] is not None else [False] * 4 for f in flags], dtype=bool)
    contra = known & ((np.isin(y, ["palm", "palm_u"]) & ~four.any(1)) | (np.isin(y, ["up", "down"]) & four.all(1)))
    figures["tracker_contradicts"] = {
        "frames": int(contra.sum()),
        "share": round(float(contra.mean()), 4),
        "best_accuracy_on_them": round(float(ok[contra].mean()), 3) if contra.any() else None,
        "best_calls_them_the_pair": round(float(np.mean([PAIRS[t] == p for t, p in zip(y[contra], pred[contra])])), 3)
        if contra.any()
        else None,
        "best_accuracy_on_the_rest": round(float(ok[~contra].mean()), 4),
    }
    figures["with_user_frames"] = {} if args.quick else with_user_frames(feats["hand_frame"], y, users)
    if figures["with_user_frames"]:
        print(f"svm_rbf/hand_frame given k frames of each pose of the held-out user: {figures['with_user_frames']}")
    print(f"best: {name} {acc:.4f}; per user {figures['best']['per_user']}")
    print(f"confusions: {figures['best']['confusions']}")
    print(f"frames the tracker contradicts: {figures['tracker_contradicts']}")
    emit("static_ceiling", figures, args, goals={"best.accuracy": ">= 0.97"})
    return 0


if __name__ == "__main__":
    sys.exit(main())
