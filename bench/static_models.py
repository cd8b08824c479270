"""Learned static recognizers against the rules, on real users they never saw.

    python bench/static_models.py [--folds 3] [--quick] [--features pose_v1|pose_v2] [--parts ...]

1. shared/data/mmhgr, 16 poses, 3 folds of 6 held-out users (``--folds 18``: leave one
   user out): accuracy, ECE (of every held-out frame pooled, and the mean of the folds'),
   abstention and accuracy on what is not abstained, ms per frame (batch of 1);
2. the same folds with examples/labels/mmhgr.yaml (6 classes): rules vs GP vs BNN;
3. rejection: train without one pose (on each fold), AUROC of the epistemic uncertainty (and of
   1 - max probability) for telling that pose from the known ones, and the share
   of its frames that come out `unknown` at the default rule;
4. training time for 10,000 frames;
5. (``--parts calibrated``) 16 poses with the temperature fitted on held-out
   training users (``train static --calibrate``): accuracy, ECE;
6. (``--parts baseline``) a reference point: a softmax regression on
   hand-frame features (fingertips about the palm and bone directions in the hand's
   axes, palm normal and direction), same folds.
The last line is JSON.
"""

import sys
import time
from pathlib import Path

import numpy as np
import torch
from benchlib import bench_parser, emit

from gesturefsm.hand.dataset import load_label_map, scan
from gesturefsm.recognize.static import model as staticmodel
from gesturefsm.learn.evaluate import evaluate_deterministic, prepare
from gesturefsm.recognize.rules.gestureset import load_gestures
from gesturefsm.recognize.static.learned import auroc, ece
from gesturefsm.recognize.static.data import StaticData, load_static

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data" / "mmhgr"


def score(model, x, labels):
    p, ent, epi, lab = model.predict_features(model.features_from_pose(x))
    truth = np.array([model.classes.index(l) for l in labels])
    acc = float((p.argmax(1) == truth).mean())
    unk = lab == "unknown"
    judged = (
        float((np.array(lab, dtype=object)[~unk] == np.array(labels, dtype=object)[~unk]).mean())
        if (~unk).any()
        else None
    )
    return {
        "accuracy": acc,
        "ece": ece(p, truth),
        "abstention_rate": float(unk.mean()),
        "accuracy_judged": judged,
        "_pooled": (p, truth, tuple(model.classes)),
    }


def mean_of_folds(rows):
    """Fold means, and the ECE of every held-out frame pooled (per fold it is biased up on small
    folds: one user's ~190 frames over 15 bins)."""
    if len({r["_pooled"][2] for r in rows}) != 1:
        raise ValueError("folds' models have different classes: their probabilities cannot be pooled")
    p = np.vstack([r["_pooled"][0] for r in rows])
    truth = np.concatenate([r["_pooled"][1] for r in rows])
    out = mean_of([{k: v for k, v in r.items() if k != "_pooled"} for r in rows])
    out["ece_fold_mean"] = out.pop("ece")
    out["ece_pooled"] = round(ece(p, truth), 4)
    return out


def mean_of(rows):
    keys = rows[0].keys()
    out = {}
    for k in keys:
        vals = [r[k] for r in rows if r[k] is not None]
        out[k] = round(float(np.mean(vals)), 4) if vals else None
    return out


def ms_per_frame(model, x, n=200):
    z = model.features_from_pose(x[:n])
    t0 = time.perf_counter()
    for row in z:
        model.predict_features(row[None])
    return (time.perf_counter() - t0) / len(z) * 1e3


def main() -> int:
    ap = bench_parser(__doc__)
    ap.add_argument("--folds", type=int, default=3)
    ap.add_argument("--features", default="pose_v1", help="pose feature set (pose_v1, pose_v2)")
    ap.add_argument(
        "--parts",
        default="poses,mapped,rejection,training",
        help="which measurements (comma-separated): poses, mapped, rejection, training",
    )
    args = ap.parse_args()
    torch.set_num_threads(1)
    epochs = {"gp": 2, "bnn": 2} if args.quick else {"gp": None, "bnn": None}
    if args.quick:  # the first fold of each part asked for, a few epochs
        args.parts = "poses"
    fold_ids = range(1 if args.quick else args.folds)
    files = scan(DATA)
    data = load_static(files, {}, feature_set=args.features)
    if args.quick:  # every tenth frame: the fit and the scoring run, in seconds
        data = StaticData(data.x[::10], data.rows[::10], data.labels[::10], data.users[::10])
    fs = {"feature_set": args.features}
    users = sorted(set(data.users))
    ua = np.array(data.users)
    figures = {}
    parts = set(args.parts.split(","))

    # 1. 16 poses
    for kind in ("gp", "bnn") if "poses" in parts else ():
        rows, ms = [], []
        for k in fold_ids:
            te = np.isin(ua, users[k :: args.folds])
            m = staticmodel.train(
                data.x[~te], [l for l, t in zip(data.labels, te) if not t], kind, epochs=epochs[kind], **fs
            )
            rows.append(score(m, data.x[te], [l for l, t in zip(data.labels, te) if t]))
            ms.append(ms_per_frame(m, data.x[te]))
        figures[f"mmhgr16_{kind}"] = mean_of_folds(rows)
        figures[f"mmhgr16_{kind}"]["ms_per_frame"] = round(float(np.median(ms)), 3)
        print(f"mmhgr 16 poses, {kind}: {figures[f'mmhgr16_{kind}']}")

    # 2. the label map: rules vs learned
    if "mapped" in parts:
        lmap = load_label_map(ROOT / "examples" / "labels" / "mmhgr.yaml")
        mapped = [lmap.get(l, l) for l in data.labels]
        gs = load_gestures()
        prep = prepare(files, lmap, set(gs.names))
        det = []
        for k in fold_ids:
            test_users = set(users[k :: args.folds])
            det.append(evaluate_deterministic(gs, [d for d in prep if d.file.user in test_users]).accuracy)
        figures["mapped_rules"] = {"accuracy": round(float(np.mean(det)), 4)}
        for kind in ("gp", "bnn"):
            rows = []
            for k in fold_ids:
                te = np.isin(ua, users[k :: args.folds])
                m = staticmodel.train(
                    data.x[~te], [l for l, t in zip(mapped, te) if not t], kind, epochs=epochs[kind], **fs
                )
                rows.append(score(m, data.x[te], [l for l, t in zip(mapped, te) if t]))
            figures[f"mapped_{kind}"] = mean_of_folds(rows)
        print(
            f"mapped (6 classes): rules {figures['mapped_rules']}, gp {figures['mapped_gp']}, bnn {figures['mapped_bnn']}"
        )

    # 3. rejection of a pose never seen, on every fold (one fold alone swings by 0.04)
    if "rejection" in parts:
        out_pose = "C"
        seen = np.array([l != out_pose for l in data.labels])
        for kind in ("gp", "bnn"):
            folds = []
            for k in fold_ids:
                te = np.isin(ua, users[k :: args.folds])
                m = staticmodel.train(
                    data.x[~te & seen],
                    [l for l, t, s in zip(data.labels, te, seen) if not t and s],
                    kind,
                    epochs=epochs[kind],
                    **fs,
                )
                p, ent, epi, lab = m.predict_features(m.features_from_pose(data.x[te]))
                novel = ~seen[te]
                folds.append(
                    {
                        "auroc_epistemic": auroc(epi[novel], epi[~novel]),
                        "auroc_max_prob": auroc(-p.max(1)[novel], -p.max(1)[~novel]),
                        "auroc_entropy": auroc(ent[novel], ent[~novel]),
                        "unknown_share": float((lab[novel] == "unknown").mean()),
                        "known_unknown_share": float((lab[~novel] == "unknown").mean()),
                    }
                )
            figures[f"reject_{kind}"] = {
                "pose": out_pose,
                **mean_of(folds),
                "auroc_max_prob_folds": [round(f["auroc_max_prob"], 3) for f in folds],
                "auroc_epistemic_folds": [round(f["auroc_epistemic"], 3) for f in folds],
            }
            print(f"rejection of unseen pose {out_pose!r}, {kind}: {figures[f'reject_{kind}']}")

    # 4. training time for 10,000 frames
    if "training" in parts:
        reps = int(np.ceil(10000 / len(data.x)))
        x10 = np.vstack([data.x] * reps)[:10000] + np.random.default_rng(0).normal(0, 0.01, (10000, data.x.shape[1]))
        l10 = (data.labels * reps)[:10000]
        for kind in ("gp", "bnn"):
            t0 = time.perf_counter()
            staticmodel.train(x10, l10, kind, epochs=epochs[kind], **fs)
            figures[f"train_10k_{kind}_s"] = round(time.perf_counter() - t0, 1)
        print(f"training on 10,000 frames: gp {figures['train_10k_gp_s']} s, bnn {figures['train_10k_bnn_s']} s")
    # 5. calibrated on held-out training users
    if "calibrated" in parts:
        rows, temps = [], []
        for k in fold_ids:
            te = np.isin(ua, users[k :: args.folds])
            m = staticmodel.train(
                data.x[~te],
                [l for l, t in zip(data.labels, te) if not t],
                "gp",
                epochs=epochs["gp"],
                calibrate_users=[u for u, t in zip(data.users, te) if not t],
                **fs,
            )
            rows.append(score(m, data.x[te], [l for l, t in zip(data.labels, te) if t]))
            temps.append(m.clf.temperature)
        figures["mmhgr16_gp_calibrated"] = {**mean_of_folds(rows), "temperatures": temps}
        print(f"mmhgr 16 poses, gp calibrated: {figures['mmhgr16_gp_calibrated']}")

    # 6. a linear baseline on hand-frame features
    if "baseline" in parts:
        accs = []
        hf = hand_frame(data.rows)
        for k in fold_ids:
            te = np.isin(ua, users[k :: args.folds])
            accs.append(
                softmax_regression(
                    hf[~te],
                    [l for l, t in zip(data.labels, te) if not t],
                    hf[te],
                    [l for l, t in zip(data.labels, te) if t],
                )
            )
        figures["baseline_logistic_hand_frame"] = {
            "accuracy": round(float(np.mean(accs)), 4),
            "folds": [round(a, 4) for a in accs],
        }
        print(f"softmax regression on hand-frame features: {figures['baseline_logistic_hand_frame']}")
    emit(
        "static_models",
        figures,
        args,
        goals={"mmhgr16_gp.accuracy": ">= 0.95", "mmhgr16_gp.ece_pooled": "<= 0.05"},
    )
    return 0


def hand_frame(rows: np.ndarray) -> np.ndarray:
    """Fingertips about the palm (in hand sizes) and bone directions, both in the hand's axes; palm axes."""
    from gesturefsm.hand.features import FEATURE_INDEX, I_HAND_SIZE, S_PALM, S_TIPS
    from gesturefsm.recognize.static.poseset import POSE_SETS

    n_idx = [FEATURE_INDEX[f"normal.{a}"] for a in "xyz"]
    d_idx = [FEATURE_INDEX[f"direction.{a}"] for a in "xyz"]
    y_ax, z_ax = -rows[:, n_idx], -rows[:, d_idx]
    axes = np.stack([np.cross(y_ax, z_ax), y_ax, z_ax], 1)
    tips = (rows[:, S_TIPS].reshape(len(rows), 5, 3) - rows[:, S_PALM][:, None]) / rows[:, I_HAND_SIZE, None, None]
    tips = np.einsum("nij,nbj->nbi", axes, tips).reshape(len(rows), -1)
    bones = POSE_SETS.get("pose_v2").fn(rows)[:, len(POSE_SETS.get("pose_v1").names) :]
    return np.column_stack((tips, bones, rows[:, n_idx], rows[:, d_idx]))


def softmax_predict(x, labels, x_test, l2: float = 1e-3) -> list[str]:
    """Multinomial logistic regression (L-BFGS, L2) on standardised features: predicted labels."""
    classes = sorted(set(labels))
    mean, std = x.mean(0), x.std(0) + 1e-6
    xt = torch.as_tensor((x - mean) / std, dtype=torch.float64)
    yt = torch.as_tensor([classes.index(l) for l in labels])
    w = torch.zeros(x.shape[1], len(classes), dtype=torch.float64, requires_grad=True)
    b = torch.zeros(len(classes), dtype=torch.float64, requires_grad=True)
    opt = torch.optim.LBFGS([w, b], max_iter=500, line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        loss = torch.nn.functional.cross_entropy(xt @ w + b, yt) + l2 * (w * w).sum()
        loss.backward()
        return loss

    opt.step(closure)
    with torch.no_grad():
        pred = (torch.as_tensor((x_test - mean) / std) @ w + b).argmax(1).numpy()
    return [classes[p] for p in pred]


def softmax_regression(x, labels, x_test, labels_test, l2: float = 1e-3) -> float:
    """Test accuracy of softmax_predict."""
    return float(np.mean([p == l for p, l in zip(softmax_predict(x, labels, x_test, l2), labels_test)]))


if __name__ == "__main__":
    sys.exit(main())
