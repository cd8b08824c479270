"""SHREC'17 train split (issue 20): the landmark network against the thesis's DTW 1-NN and ProMPs,
cross-validated by subject; and guinevere leave-one-user-out with the network.

    python bench/shrec.py [--parts net14,net28,dtw,promp,guinevere,latency] [--folds 5] [--epochs N]

1. ../shared/data/shrec17 (the official *train* split: 20 subjects, 1960 sequences):
   5 folds of 4 subjects each (subjects in numeric order, fold k = every 5th from the
   k-th), train on 16 subjects, test on the other 4. Top-class accuracy (as the
   papers report it; the temperature does not change the top class, so the folds
   train without the calibration model) for the net with 14 and 28 classes, DTW
   1-NN (the default trajectory, exact banded DTW, LB_Keogh pruning) and the ProMP
   log-likelihood, 14 classes. The official test split (8 other subjects) is not
   here: others run it.
2. ms per query: each held-out window classified alone (batch of 1) with torch on
   one thread, from the track (landmarks, resampling, network) to the class. The
   ``latency`` part times 300 SHREC windows through the 14-class network alone (the
   cost does not depend on the weights) in wall and in process CPU time: on shared
   cores the wall time is mostly waiting for a core, the CPU time is the work.
3. ../shared/data/guinevere (3 users, Leap): the net trained on two users, tested on
   the third, each in turn; DTW 1-NN's 92.4% is the anchor (bench/dynamic_methods.py).
Tracks are built from the files' frames directly (Track.from_hands), which for
these clean one-hand files equals what ``gesturefsm train`` builds through the hand
pipeline (checked on the first file) in a third of the time.
The last line is JSON.
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from gesturefsm.hand.dataset import scan
from gesturefsm.hand.recording import load_any
from gesturefsm.recognize.dynamic import model as dynamicmodel
from gesturefsm.recognize.dynamic import net as dynamicnet
from gesturefsm.recognize.dynamic.data import load_dynamic, track_of
from gesturefsm.recognize.dynamic.trajectory import Track

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data"


def shrec_tracks(classes: int):
    files = scan(DATA / "shrec17", classes)
    tracks = []
    for f in files:
        frames, _ = load_any(f.path)
        tracks.append(Track.from_hands([x.timestamp for x in frames], [x.hands[0] for x in frames]))
    ref = track_of(load_any(files[0].path)[0])
    assert np.array_equal(ref.joints, tracks[0].joints, equal_nan=True) and np.array_equal(ref.t, tracks[0].t)
    return tracks, [f.label for f in files], [f.user for f in files]


def subject_folds(users, k: int):
    subs = sorted(set(users), key=lambda s: int(s.split("_")[1]))
    return [subs[i::k] for i in range(k)]


def timed_queries(model, tracks):
    """(top-class indices, ms per query) with each query alone."""
    top, ms = [], []
    for tr in tracks:
        t0 = time.perf_counter()
        p = model.predict([tr])
        ms.append((time.perf_counter() - t0) * 1e3)
        top.append(int(p.probs[0].argmax()))
    return np.array(top), np.array(ms)


def cross_validate(kind, tracks, labels, users, groups, epochs=None, log=print):
    accs, ms_all, right, n, train_s = [], [], 0, 0, []
    for k, held in enumerate(groups):
        te = np.isin(users, held)
        tr_i, te_i = np.flatnonzero(~te), np.flatnonzero(te)
        t0 = time.perf_counter()
        part = ([tracks[i] for i in tr_i], [labels[i] for i in tr_i], [users[i] for i in tr_i])
        if kind == "net":
            o = dynamicnet.NetOptions(**({"epochs": epochs} if epochs else {}))
            m = dynamicnet.train(*part, o, calibrate=False)
        else:
            m = dynamicmodel.train(*part, opts=dynamicmodel.Options(method=kind))
        train_s.append(time.perf_counter() - t0)
        top, ms = timed_queries(m, [tracks[i] for i in te_i])
        truth = np.array([m.classes.index(labels[i]) for i in te_i])
        acc = float((top == truth).mean())
        accs.append(acc)
        ms_all.append(ms)
        right += int((top == truth).sum())
        n += len(te_i)
        log(
            f"  {kind} fold {k} (subjects {', '.join(h.split('_')[1] for h in held)}): {acc:.1%} of {len(te_i)}, "
            f"trained in {train_s[-1]:.0f} s, {np.median(ms):.2f} ms per query (p50)"
        )
    ms = np.concatenate(ms_all)
    return {
        "accuracy": right / n,
        "fold_accuracy": [round(a, 4) for a in accs],
        "fold_sd": round(float(np.std(accs)), 4),
        "ms_per_query_p50": round(float(np.median(ms)), 3),
        "ms_per_query_mean": round(float(ms.mean()), 3),
        "train_s_mean": round(float(np.mean(train_s)), 1),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--parts", default="net14,net28,dtw,promp,guinevere")
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--only-folds", help="run only these fold indices (comma-separated), e.g. for a quick look")
    ap.add_argument("--epochs", type=int, help="net epochs (default: NetOptions')")
    ap.add_argument("--guinevere-epochs", type=int, default=150)
    args = ap.parse_args()
    torch.set_num_threads(1)
    parts = args.parts.split(",")
    t0 = time.perf_counter()
    out = {
        "net_parameters_14": dynamicnet.parameter_count(dynamicnet.DDNet(14)),
        "net_options": {k: v for k, v in dynamicnet.NetOptions().__dict__.items()},
    }
    if any(p in parts for p in ("net14", "net28", "dtw", "promp")):
        tracks, labels28, users = shrec_tracks(28)
        labels14 = [l.rsplit("_", 1)[0] for l in labels28]
        groups = subject_folds(users, args.folds)
        if args.only_folds:
            groups = [groups[int(i)] for i in args.only_folds.split(",")]
        out["folds"] = [[int(s.split("_")[1]) for s in g] for g in groups]
        print(f"SHREC'17 train split: {len(tracks)} sequences, {len(set(users))} subjects, folds {out['folds']}")
        for part, kind, labels in (
            ("net14", "net", labels14),
            ("net28", "net", labels28),
            ("dtw", "knn", labels14),
            ("promp", "promp", labels14),
        ):
            if part in parts:
                r = cross_validate(kind, tracks, labels, users, groups, args.epochs, lambda s: print(s, flush=True))
                print(
                    f"{part}: {r['accuracy']:.1%} (folds sd {r['fold_sd']:.1%}), {r['ms_per_query_p50']:.2f} ms "
                    f"per query p50, {r['train_s_mean']:.0f} s to train a fold",
                    flush=True,
                )
                out.update({f"{part}_{k}": v for k, v in r.items()})
    if "latency" in parts:
        files = scan(DATA / "shrec17")[::6][:300]
        tracks = [track_of(load_any(f.path)[0]) for f in files]
        m = dynamicnet.NetModel(dynamicnet.NetOptions(), [str(i) for i in range(14)], dynamicnet.DDNet(14).eval())
        m.predict(tracks[:5])
        wall, cpu = [], []
        for tr in tracks:
            w0, c0 = time.perf_counter(), time.process_time()
            m.predict([tr])
            wall.append((time.perf_counter() - w0) * 1e3)
            cpu.append((time.process_time() - c0) * 1e3)
        out.update(
            latency_ms_wall_p50=round(float(np.median(wall)), 3),
            latency_ms_wall_p95=round(float(np.percentile(wall, 95)), 3),
            latency_ms_cpu_p50=round(float(np.median(cpu)), 3),
            latency_ms_cpu_mean=round(float(np.mean(cpu)), 3),
            latency_queries=len(tracks),
        )
        print(
            f"one window, batch of 1, one thread: wall p50 {np.median(wall):.2f} ms, "
            f"CPU p50 {np.median(cpu):.2f} ms, CPU mean {np.mean(cpu):.2f} ms"
        )
    if "guinevere" in parts:
        data = load_dynamic(scan(DATA / "guinevere"))
        o = dynamicnet.NetOptions(epochs=args.guinevere_epochs)
        right, n, accs, ms_all = 0, 0, {}, []
        for u in sorted(set(data.users)):
            tr = [i for i, x in enumerate(data.users) if x != u]
            te = [i for i, x in enumerate(data.users) if x == u]
            part = data.subset(tr)
            m = dynamicnet.train(part.tracks, part.labels, part.users, o, calibrate=False)
            top, ms = timed_queries(m, [data.tracks[i] for i in te])
            truth = np.array([m.classes.index(data.labels[i]) for i in te])
            accs[u] = round(float((top == truth).mean()), 4)
            right += int((top == truth).sum())
            n += len(te)
            ms_all.append(ms)
            print(f"  guinevere user {u}: {accs[u]:.1%} of {len(te)}", flush=True)
        out.update(
            guinevere_net_accuracy=round(right / n, 4),
            guinevere_net_user_accuracy=accs,
            guinevere_net_ms_per_query_p50=round(float(np.median(np.concatenate(ms_all))), 3),
            guinevere_net_epochs=args.guinevere_epochs,
            guinevere_dtw_anchor=0.924,
        )
        print(f"guinevere leave-one-user-out, net: {right / n:.1%} (DTW 1-NN: 92.4%)")
    out["bench_s"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
