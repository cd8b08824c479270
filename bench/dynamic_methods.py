"""Dynamic gestures: thesis tables 6.6/6.7 redone on real users the model never saw.

    python bench/dynamic_methods.py [--fastdtw-queries 8] [--quick]

shared/data/guinevere, 17 gestures, 3 users: train on two, test on the third, for
each choice of the held-out user.
1. every method x distance: knn (each with each), sample (one random recording
   per class), promp-mean (the ProMP mean per class) x {dtw (exact, banded),
   fastdtw, euclidean}, and the ProMP log-likelihood: accuracy of the top class and
   ms per query. fastdtw is pure Python here (~30 ms a pair), so its knn row scores
   only the first N queries of each fold (N = --fastdtw-queries) and says so;
2. the channels: palm path only (eq. 6.38 min-max and metres), palm + fingertips,
   the default set (chosen on these folds: an optimistic figure, say so), and the
   honest version: for each held-out user, one of those candidate sets is chosen
   by the two training users alone (train on one, test on the other), then tested;
3. abstention at the default rule: unknown share, accuracy of what is named, ECE;
4. each with each against all recordings but the query (275 templates): ms per
   query, DTWs run after LB_Keogh pruning, vs the same without pruning (both in
   dtaidistance's C; bench/dtw.py sets C against numpy).
fastdtw rows need the ``thesis`` extra and are left out, said so, without it.
--quick runs every section on a few synthetic users. The last line is JSON;
bench/results/dynamic_methods.json keeps it.
"""

import importlib.util
import time
from pathlib import Path

import numpy as np
from benchlib import bench_parser, emit

from gesturefsm.hand.dataset import scan
from gesturefsm.recognize.dynamic import dtw
from gesturefsm.recognize.dynamic.data import load_dynamic, synthetic_dynamic
from gesturefsm.recognize.dynamic.model import DynamicModel, Options, leave_one_user_out, train
from gesturefsm.recognize.static.learned import ece
from gesturefsm.recognize.dynamic.trajectory import TrajectorySpec

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data" / "guinevere"


# the candidate channel sets of the honest row: chosen per held-out user on the other two
CHANNEL_SETS = {
    "palm + fingertips": {"palm": 1.0, "tips": 1.0},
    "palm + curl + pinch + orientation": {"palm": 2.0, "curl": 2.0, "pinch": 1.0, "normal": 1.0, "direction": 1.0},
    "default": dict(TrajectorySpec().channels),
    "default, equal weights": {k: 1.0 for k in TrajectorySpec().channels},
    "palm + velocity + fingertips": {"palm": 1.0, "palm_velocity": 1.0, "tips": 1.0},
}


def folds(data, opts, spec=None, max_queries=None):
    right, n, ms, probs, truth, labels = 0, 0, [], [], [], []
    for f in leave_one_user_out(data, spec, opts, max_queries):
        p = f.prediction
        t = np.array([f.model.classes.index(data.labels[i]) for i in f.test])
        right += int((p.probs.argmax(1) == t).sum())
        n += len(f.test)
        ms.append(p.ms_per_query)
        probs.append(p.probs)
        truth.append(t)
        labels += p.labels
    return {
        "accuracy": right / n,
        "ms_per_query": float(np.mean(ms)),
        "queries": n,
        "probs": np.vstack(probs),
        "truth": np.concatenate(truth),
        "labels": labels,
        "classes": f.model.classes,
    }


def main():
    ap = bench_parser(__doc__)
    ap.add_argument("--fastdtw-queries", type=int, default=8)
    args = ap.parse_args()
    t0 = time.perf_counter()
    if args.quick:
        data = synthetic_dynamic(users=3, reps=1)
        args.fastdtw_queries = 2
    else:
        data = load_dynamic(scan(DATA))
    has_fastdtw = importlib.util.find_spec("fastdtw") is not None
    print(
        f"loaded {len(data.tracks)} recordings of {len(set(data.labels))} gestures, "
        f"{len(set(data.users))} users in {time.perf_counter() - t0:.1f} s"
    )
    out = {}

    print("\n1. method x distance (train on 2 users, test on the 3rd, 3 folds)")
    print(f"{'method':12s} {'distance':10s} {'accuracy':>9s} {'ms/query':>9s}  note")
    dists = ("dtw", "fastdtw", "euclidean") if has_fastdtw else ("dtw", "euclidean")
    if not has_fastdtw:
        print("  (fastdtw rows left out: pip install 'gesturefsm[thesis]')")
    rows = [(m, d) for m in ("knn", "sample", "promp-mean") for d in dists]
    rows.append(("promp", "likelihood"))
    for method, dist in rows:
        o = Options(method=method, distance="dtw" if dist == "likelihood" else dist)
        mq = args.fastdtw_queries if (dist == "fastdtw" and method == "knn") else None
        r = folds(data, o, max_queries=mq)
        note = f"first {r['queries']} queries only" if mq else ""
        print(f"{method:12s} {dist:10s} {r['accuracy']:9.1%} {r['ms_per_query']:9.2f}  {note}")
        key = f"{method}_{dist}".replace("-", "_")
        out[f"{key}_accuracy"] = round(r["accuracy"], 4)
        out[f"{key}_ms_per_query"] = round(r["ms_per_query"], 3)

    print("\n2. channels (knn, exact DTW)")
    for name, spec in [
        ("palm, eq. 6.38 min-max", TrajectorySpec(channels={"palm": 1.0}, scale="minmax")),
        ("palm, metres", TrajectorySpec(channels={"palm": 1.0})),
        ("palm + fingertips", TrajectorySpec(channels={"palm": 1.0, "tips": 1.0})),
        ("default (tuned on these folds)", TrajectorySpec()),
    ]:
        r = folds(data, Options(), spec)
        print(f"  {name:32s} {r['accuracy']:7.1%}")
        out[
            "channels_"
            + name.split(" (")[0]
            .replace(", ", "_")
            .replace(" + ", "_")
            .replace(" ", "_")
            .replace(".", "")
            .replace("-", "")
        ] = round(r["accuracy"], 4)

    cands = CHANNEL_SETS
    right = n = 0
    picks = []
    for u in sorted(set(data.users)):
        inner_data = data.subset(i for i, x in enumerate(data.users) if x != u)
        inner = {
            name: folds(inner_data, Options(), TrajectorySpec(channels=ch))["accuracy"] for name, ch in cands.items()
        }
        best = max(inner, key=inner.get)
        picks.append(best)
        m = train(
            inner_data.tracks, inner_data.labels, inner_data.users, TrajectorySpec(channels=cands[best]), Options()
        )
        te = [i for i, x in enumerate(data.users) if x == u]
        p = m.predict([data.tracks[i] for i in te])
        right += sum(m.classes[j] == data.labels[i] for j, i in zip(p.probs.argmax(1), te))
        n += len(te)
    print(f"  channels chosen inside each fold ({', '.join(picks)}): {right / n:.1%}")
    out["channels_nested_selection"] = round(right / n, 4)

    print("\n3. abstention at the default rule (knn, dtw)")
    r = folds(data, Options())
    lab = np.array(r["labels"], dtype=object)
    names = np.array(r["classes"], dtype=object)[r["truth"]]
    unk = lab == "unknown"
    judged = float((lab[~unk] == names[~unk]).mean())
    e = ece(r["probs"], r["truth"])
    print(f"  top class {r['accuracy']:.1%}; unknown {unk.mean():.1%}; named and right {judged:.1%}; ECE {e:.3f}")
    out.update(knn_unknown_rate=round(float(unk.mean()), 4), knn_accuracy_judged=round(judged, 4), knn_ece=round(e, 4))

    print("\n4. each with each against all other recordings")
    full = train(data.tracks, data.labels, data.users)
    series = [full.series(t) for t in data.tracks]
    ms, runs, ms_all = [], [], []
    for i, s in enumerate(series):
        keep = np.arange(len(series)) != i
        m = DynamicModel(full.spec, full.opts, full.classes, full.templates[keep], full.template_class[keep])
        t1 = time.perf_counter()
        _, r_ = m.class_distances(s)
        ms.append((time.perf_counter() - t1) * 1e3)
        runs.append(r_)
        if i % 10 == 0:
            t1 = time.perf_counter()
            dtw.dtw_many(s[:: full.opts.downsample], m.templates, full.opts.band)
            ms_all.append((time.perf_counter() - t1) * 1e3)
    n_t = len(series) - 1
    print(
        f"  {n_t} templates: p50 {np.median(ms):.2f} ms, p95 {np.percentile(ms, 95):.2f} ms per query; "
        f"{np.mean(runs):.0f} exact DTWs after pruning; all {n_t} without pruning {np.median(ms_all):.2f} ms"
    )
    out.update(
        templates=n_t,
        each_with_each_ms_p50=round(float(np.median(ms)), 3),
        each_with_each_ms_p95=round(float(np.percentile(ms, 95)), 3),
        dtw_runs_per_query=round(float(np.mean(runs)), 1),
        unpruned_ms_p50=round(float(np.median(ms_all)), 3),
    )
    out["bench_s"] = round(time.perf_counter() - t0, 1)
    emit("dynamic_methods", out, args, goals={"knn_dtw_accuracy": "thesis table 6.6: each with each, fastdtw"})


if __name__ == "__main__":
    main()
