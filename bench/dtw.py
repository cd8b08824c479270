"""Dynamic kNN: DTW in C against the numpy reference, the unseen user's accuracy and query latency,
and the default chosen by leave-one-user-out.

    python bench/dtw.py [--runs 3] [--quick]

shared/data/guinevere, 17 gestures, users 01-03.
1. C vs numpy on the same pairs: each of user 03's recordings against the 184
   templates of users 01 and 02, every pair (no pruning) in dtaidistance's C and
   in our numpy DP, and the pruned k-nearest search (LB_Keogh on 8 principal
   axes, then DTW) with either; the largest distance difference; and how many of
   one query's true distances dtaidistance's own ``use_pruning`` loses (its
   ``ub_euclidean`` bound is for squared point costs, not ours);
2. the unseen user: the default model trained without user 03, as
   ``gesturefsm train dynamic --exclude-users 03``, then each of user 03's 92
   recordings queried alone, ``--runs`` times: top-class accuracy, the query's
   p50 and p99 (ms), exact DTWs a query;
Times are wall clock; on a shared machine a process waits for a core, so each is
also given in the thread's own CPU time (``*_cpu_ms``), which the wait leaves out,
and the speed-ups are taken on CPU time.
3. the choice (skipped by --quick): candidate options scored by leave-one-user-out
   over users 01, 02, 03 (train on two, test the third, 276 queries pooled). The
   rule, written before the results were seen: the default stays unless a
   candidate gets at least 2 more of the 276 right (0.7 points; one recording is
   noise) at a query p50 within 1 ms; among those, the most right, ties to the
   fewest changes.
The last line is JSON; bench/results/dtw.json keeps it.
"""

import time
from pathlib import Path

import numpy as np
from benchlib import bench_parser, emit

from gesturefsm.hand.dataset import scan, select_users
from gesturefsm.recognize.dynamic import dtw
from gesturefsm.recognize.dynamic.data import load_dynamic, synthetic_dynamic
from gesturefsm.recognize.dynamic.model import Options, leave_one_user_out, train
from gesturefsm.recognize.dynamic.trajectory import DEFAULT_CHANNELS, TrajectorySpec

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data" / "guinevere"
HELD_OUT = "03"

# the candidates of section 3: name -> (trajectory spec, options); "default" first
CANDIDATES = {
    "default (k 1, band 0.1)": (TrajectorySpec(), Options()),
    "band 0.15": (TrajectorySpec(), Options(band=0.15)),
    "band 0.2": (TrajectorySpec(), Options(band=0.2)),
    "k 2, mean": (TrajectorySpec(), Options(k=2)),
    "k 2, harmonic": (TrajectorySpec(), Options(k=2, vote="harmonic")),
    "k 3, harmonic": (TrajectorySpec(), Options(k=3, vote="harmonic")),
    "derivative 0.05": (TrajectorySpec(derivative=0.05), Options()),
    "derivative 0.2": (TrajectorySpec(derivative=0.2), Options()),
    "+ palm velocity 0.5": (TrajectorySpec(channels={**DEFAULT_CHANNELS, "palm_velocity": 0.5}), Options()),
    "+ index tip": (TrajectorySpec(channels={**DEFAULT_CHANNELS, "index_tip": 1.0}), Options()),
    "full length (downsample 1)": (TrajectorySpec(), Options(downsample=1)),
}


def timed(fn, *args):
    """``fn(*args)``, its wall time (ms) and its CPU time in this thread (ms)."""
    t0, c0 = time.perf_counter(), time.thread_time()
    out = fn(*args)
    return out, (time.perf_counter() - t0) * 1e3, (time.thread_time() - c0) * 1e3


def c_against_numpy(queries, templates, band):
    """Section 1: the same pairs in C and in numpy, all of them and pruned."""
    ms = {k: ([], []) for k in ("c", "np", "pc", "pn")}  # wall, cpu
    runs, diff = [], 0.0
    c_index = dtw.TemplateIndex(templates, band)
    np_index = dtw.TemplateIndex(templates, band)
    np_index.c = False  # the same search, each DTW by the numpy reference

    def note(key, wall, cpu):
        ms[key][0].append(wall)
        ms[key][1].append(cpu)

    for q in queries:
        c, *t = timed(dtw.dtw_many, q, templates, band)
        note("c", *t)
        ref, *t = timed(dtw.dtw_reference, q, templates, band)
        note("np", *t)
        diff = max(diff, float(np.abs(c - ref).max()))
        (_, dc, r), *t = timed(c_index.nearest, q, 8)
        note("pc", *t)
        (_, dn, _), *t = timed(np_index.nearest, q, 8)
        note("pn", *t)
        diff = max(diff, float(np.abs(dc - dn).max()))
        runs.append(r)
    # dtaidistance's own pruning, on one query's pairs: a distance it returns as inf was cut wrongly
    from dtaidistance import dtw_ndim

    w1 = dtw.window(templates.shape[1], band) + 1
    own = [
        dtw_ndim.distance(queries[0], t, window=w1, use_c=True, use_pruning=True, inner_dist="euclidean")
        for t in templates
    ]
    lost = int(np.isinf(own).sum())
    med = {k: float(np.median(w)) for k, (w, _) in ms.items()}
    cpu = {k: float(np.median(c)) for k, (_, c) in ms.items()}
    print(
        f"  {len(templates)} templates, all pairs: C {med['c']:.2f} ms ({cpu['c']:.2f} CPU), numpy {med['np']:.2f} "
        f"({cpu['np']:.2f} CPU): {cpu['np'] / cpu['c']:.1f}x; pruned 8-nearest: C {med['pc']:.3f} ms "
        f"({cpu['pc']:.3f} CPU), numpy {med['pn']:.2f} ({cpu['pn']:.2f} CPU): {cpu['pn'] / cpu['pc']:.1f}x, "
        f"{np.mean(runs):.1f} DTWs; largest difference {diff:.1e}; "
        f"dtaidistance's use_pruning lost {lost} of {len(templates)} distances"
    )
    return {
        "templates": len(templates),
        "all_pairs_c_ms_p50": round(med["c"], 3),
        "all_pairs_numpy_ms_p50": round(med["np"], 3),
        "all_pairs_c_cpu_ms_p50": round(cpu["c"], 3),
        "all_pairs_numpy_cpu_ms_p50": round(cpu["np"], 3),
        "all_pairs_speedup_x": round(cpu["np"] / cpu["c"], 1),
        "pruned_c_ms_p50": round(med["pc"], 3),
        "pruned_numpy_ms_p50": round(med["pn"], 3),
        "pruned_c_cpu_ms_p50": round(cpu["pc"], 3),
        "pruned_numpy_cpu_ms_p50": round(cpu["pn"], 3),
        "pruned_speedup_x": round(cpu["pn"] / cpu["pc"], 1),
        "pruned_dtw_runs_per_query": round(float(np.mean(runs)), 1),
        "c_numpy_max_abs_diff": diff,
        "use_pruning_lost_of_pairs": [lost, len(templates)],
    }


def unseen_user(data, runs):
    """Section 2: train without the held-out user, query each of their recordings alone."""
    tr = [i for i, u in enumerate(data.users) if u != HELD_OUT]
    te = [i for i, u in enumerate(data.users) if u == HELD_OUT]
    part = data.subset(tr)
    model = train(part.tracks, part.labels, part.users)
    series = [model.series(data.tracks[i]) for i in te]
    truth = [data.labels[i] for i in te]
    model.predict_series(series[:1])  # the index is built on first use, as in a live session
    per_run, all_ms, all_cpu, right, dtws = [], [], [], 0, []
    for _ in range(runs):
        ms = []
        right = 0
        for s, y in zip(series, truth):
            p, _, c = timed(model.predict_series, [s])
            ms.append(p.ms_per_query)
            all_cpu.append(c)
            dtws.append(p.dtw_runs)
            right += model.classes[int(p.probs[0].argmax())] == y
        per_run.append(round(float(np.median(ms)), 3))
        all_ms += ms
    acc = right / len(te)
    p50, p99 = np.percentile(all_ms, [50, 99])
    print(
        f"  trained on {len(tr)} recordings, {len(te)} queries x {runs} runs: top class {acc:.1%}; "
        f"query p50 {p50:.3f} ms (runs {per_run}), p99 {p99:.3f} ms; CPU p50 {np.median(all_cpu):.3f} ms, "
        f"p99 {np.percentile(all_cpu, 99):.3f} ms; {np.mean(dtws):.1f} DTWs a query"
    )
    return model, {
        "heldout_user": HELD_OUT,
        "heldout_queries": len(te),
        "heldout_accuracy": round(acc, 4),
        "query_ms_p50": round(float(p50), 3),
        "query_ms_p99": round(float(p99), 3),
        "query_ms_p50_per_run": per_run,
        "query_cpu_ms_p50": round(float(np.median(all_cpu)), 3),
        "query_cpu_ms_p99": round(float(np.percentile(all_cpu, 99)), 3),
        "dtw_runs_per_query": round(float(np.mean(dtws)), 1),
    }


def choose(data):
    """Section 3: every candidate by leave-one-user-out, and the rule's pick."""
    rows = {}
    for name, (spec, opts) in CANDIDATES.items():
        folds = leave_one_user_out(data, spec, opts)
        right = n = 0
        per_user, ms = {}, []
        for f in folds:
            top = [f.model.classes[j] for j in f.prediction.probs.argmax(1)]
            r = sum(a == data.labels[i] for a, i in zip(top, f.test))
            per_user[f.user] = round(r / len(f.test), 4)
            right, n = right + r, n + len(f.test)
            ms.append(f.prediction.ms_per_query)
        rows[name] = {"right": right, "queries": n, "per_user": per_user, "folds": folds}
        users = " ".join(f"{u} {a:.1%}" for u, a in per_user.items())
        print(f"  {name:28s} {right:4d}/{n} {right / n:7.1%}  ({users})  {np.mean(ms):.2f} ms a query (mean)")
    base = next(iter(rows))
    better = {k: r for k, r in rows.items() if r["right"] >= rows[base]["right"] + 2}
    for name, r in better.items():  # the latency half of the rule: each query alone, its p50
        ms = [timed(f.model.predict_series, [f.model.series(data.tracks[i])])[1] for f in r["folds"] for i in f.test]
        r["ms_p50"] = float(np.median(ms))
        print(f"  {name}: query p50 {r['ms_p50']:.3f} ms")
    better = {k: r for k, r in better.items() if r["ms_p50"] <= 1.0}
    pick = max(better, key=lambda k: better[k]["right"]) if better else base
    print(f"  the rule picks: {pick}")
    return pick, rows


def main():
    ap = bench_parser(__doc__)
    ap.add_argument("--runs", type=int, default=3, help="passes over the held-out user's queries")
    args = ap.parse_args()
    t0 = time.perf_counter()
    if args.quick:  # two synthetic users, the held-out one named as guinevere's
        data = synthetic_dynamic(users=2, reps=2)
        data.users = [HELD_OUT if u == data.users[0] else u for u in data.users]
        args.runs = 1
    else:
        data = load_dynamic(select_users(scan(DATA), None))
    print(f"{len(data.tracks)} recordings, {len(set(data.labels))} gestures, users {sorted(set(data.users))}")
    print(f"dtaidistance's C library: {'yes' if dtw.c_library() else 'MISSING (numpy runs)'}")

    print("\n2. the unseen user")
    model, figures = unseen_user(data, args.runs)
    print("\n1. C vs numpy on the same pairs")
    te = [i for i, u in enumerate(data.users) if u == HELD_OUT]
    queries = [model.series(data.tracks[i])[:: model.opts.downsample] for i in te[:: 3 if not args.quick else 4]]
    figures.update(c_against_numpy(queries, model.templates, model.opts.band))
    notes = {}
    if not args.quick:
        print("\n3. the default by leave-one-user-out (rule in the docstring)")
        pick, rows = choose(data)
        figures["louo_pick"] = pick
        figures["louo_right_of_276"] = {k: r["right"] for k, r in rows.items()}
        figures["louo_accuracy_default"] = round(rows[next(iter(rows))]["right"] / rows[next(iter(rows))]["queries"], 4)
    if figures["heldout_accuracy"] < 0.93:
        notes["heldout_accuracy"] = (
            "miss: no candidate moved user 03 off 83/92 in leave-one-user-out; its errors are pairs of gestures "
            "that differ by a path's curvature (C_swipe_up / swipe_up) or finger motion (pinch / turn)"
        )
    figures["bench_s"] = round(time.perf_counter() - t0, 1)
    emit(
        "dtw",
        figures,
        args,
        goals={"heldout_accuracy": ">= 0.93", "query_ms_p50": "<= 1", "c_numpy_max_abs_diff": "<= 1e-9"},
        notes=notes,
    )


if __name__ == "__main__":
    main()
