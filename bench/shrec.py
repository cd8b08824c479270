"""SHREC'17 train split: the landmark network against the thesis's DTW 1-NN and ProMPs,
cross-validated by subject; guinevere leave-one-user-out with the network, from scratch or pre-trained
on SHREC'17 and fine-tuned; the cost of a live query.

    python bench/shrec.py [--parts net14,net28,dtw,promp,guinevere,guinevere_ft,latency]
                          [--folds 5] [--only-folds 3,4] [--epochs N] [--filters F] [--frames L]
                          [--members M] [--candidates 1,3,5] [--quick]

1. ../shared/data/shrec17 (the official *train* split: 20 subjects, 1960 sequences):
   5 folds of 4 subjects each (subjects in numeric order, fold k = every 5th from the
   k-th), train on 16 subjects, test on the other 4. Top-class accuracy (as the
   papers report it; the temperature does not change the top class, so the folds
   train without the calibration model) for the net with 14 and 28 classes, DTW
   1-NN (the default trajectory, exact banded DTW, LB_Keogh pruning) and the ProMP
   log-likelihood, 14 classes. ``--epochs/--filters/--frames`` set the network's
   (default: NetOptions', the architecture chosen with this bench on folds 3-4). The
   official test split (8 other subjects) is held back from this project's data.
   ``--members M`` trains M independently seeded networks a fold (member k: seed k, so member 0 is
   the single net) and reports, from the same members, every ensemble size in ``--candidates`` up to
   M (the first N members), by their mean logits (the model's output) and by their mean
   probabilities (for the comparison).
   The ensemble size, stated before any ensemble ran: NetOptions.members is the
   smallest N in {1, 3, 5} whose pooled 5-fold 14-class accuracy (top class of the mean logits)
   is within 0.3 points of the best of the three, provided its live query (``latency``, CPU p50)
   is at most 2 ms and the CLI's full training (reading, the calibration ensemble on 16
   subjects, the final one on 20) at most 15 min of a core; the 28-class figures are reported,
   not chosen on. The logits, not the probabilities, are averaged unless the probabilities'
   mean is the better by at least 0.3 points on the same folds (one logit vector takes one
   temperature, fitted to the ensemble, and keeps the single net's code for the probabilities).
2. ms per query: each held-out window classified alone (batch of 1) with torch on
   one thread, from the track (landmarks, resampling, network) to the class. The
   ``latency`` part times 300 SHREC windows through a 14-class network alone (the
   cost does not depend on the weights) in wall and in process CPU time, the live path
   (for every ensemble size in ``--candidates``) and the torch path it replaced (one network)
   interleaved: on shared cores the wall time is mostly waiting for a core, the CPU time is the
   work.
3. ../shared/data/guinevere (3 users, Leap): ``guinevere``, the net trained on two users,
   tested on the third, each in turn; ``guinevere_ft``, the net pre-trained on the whole
   SHREC'17 train split (14 classes; hand21 is both trackers') and fine-tuned on the two
   users, the fine-tuning setting (or training from scratch) chosen per held-out user by
   leave-one-user-out over the two training users alone. DTW 1-NN's 92.4% is the anchor
   (bench/dynamic_methods.py).
Tracks are built from the files' frames directly (Track.from_hands), which for
these clean one-hand files equals what ``gesturefsm train`` builds through the hand
pipeline (checked on the first file) in a third of the time.
The last line is JSON.
"""

import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
from benchlib import bench_parser, emit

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


def _softmax(z):
    e = np.exp(z - z.max(-1, keepdims=True))
    return e / e.sum(-1, keepdims=True)


def ensemble_tops(model, tracks, sizes):
    """Top classes of the first N members' mean logits and mean probabilities (temperature 1), for
    each N in ``sizes``: ``{N: (logit tops, probability tops)}``."""
    folded = dynamicnet.FoldedNet(model.net)
    with dynamicnet.one_thread():
        z = np.array([folded.member_logits(dynamicnet.query_window(tr, model.opts.frames)) for tr in tracks], float)
    return {n: (z[:, :n].mean(1).argmax(1), _softmax(z[:, :n]).mean(1).argmax(1)) for n in sizes}


def cross_validate(kind, tracks, labels, users, groups, net_kw=None, log=print, names=None, sizes=()):
    net_kw = net_kw or {}
    names = names or list(range(len(groups)))
    accs, ms_all, right, n, train_s, train_cpu = [], [], 0, 0, [], []
    members = dynamicnet.NetOptions(**net_kw).members if kind == "net" else 1
    sizes = [k for k in sizes if k <= members] if kind == "net" else []
    ens = {k: {"logits": [0, []], "probs": [0, []]} for k in sizes}  # right in all, per fold
    for k, held in enumerate(groups):
        te = np.isin(users, held)
        tr_i, te_i = np.flatnonzero(~te), np.flatnonzero(te)
        t0, c0 = time.perf_counter(), time.process_time()
        part = ([tracks[i] for i in tr_i], [labels[i] for i in tr_i], [users[i] for i in tr_i])
        if kind == "net":
            o = dynamicnet.NetOptions(**net_kw)
            m = dynamicnet.train(*part, o, calibrate=False)
        else:
            m = dynamicmodel.train(*part, opts=dynamicmodel.Options(method=kind))
        train_s.append(time.perf_counter() - t0)
        train_cpu.append(time.process_time() - c0)
        top, ms = timed_queries(m, [tracks[i] for i in te_i])
        truth = np.array([m.classes.index(labels[i]) for i in te_i])
        acc = float((top == truth).mean())
        if sizes:
            tops = ensemble_tops(m, [tracks[i] for i in te_i], sizes)
            if members in tops and not np.array_equal(tops[members][0], top):  # the model's own answer
                log(f"    note: {int((tops[members][0] != top).sum())} tops differ from the model's (rounding)")
            for size, (tl, tp) in tops.items():
                for way, t in (("logits", tl), ("probs", tp)):
                    ens[size][way][0] += int((t == truth).sum())
                    ens[size][way][1].append(float((t == truth).mean()))
            log(
                "    ensembles (first N members, mean logits / mean probabilities): "
                + ", ".join(f"N={k} {ens[k]['logits'][1][-1]:.1%} / {ens[k]['probs'][1][-1]:.1%}" for k in sizes)
            )
        accs.append(acc)
        ms_all.append(ms)
        right += int((top == truth).sum())
        n += len(te_i)
        log(
            f"  {kind} fold {names[k]} (subjects {', '.join(h.split('_')[1] for h in held)}): {acc:.1%} of {len(te_i)}, "
            f"trained in {train_s[-1]:.0f} s ({train_cpu[-1]:.0f} s CPU), {np.median(ms):.2f} ms per query (p50)"
        )
    ms = np.concatenate(ms_all)
    by_size = {
        f"{way}_{k}": {
            "accuracy": round(ens[k][way][0] / n, 4),
            "fold_accuracy": [round(a, 4) for a in ens[k][way][1]],
        }
        for k in sizes
        for way in ("logits", "probs")
    }
    return {
        **({"members": members, "ensembles": by_size} if kind == "net" else {}),
        "accuracy": right / n,
        "fold_accuracy": [round(a, 4) for a in accs],
        "fold_sd": round(float(np.std(accs)), 4),
        "ms_per_query_p50": round(float(np.median(ms)), 3),
        "ms_per_query_mean": round(float(ms.mean()), 3),
        "train_s_mean": round(float(np.mean(train_s)), 1),
        "train_cpu_s_mean": round(float(np.mean(train_cpu)), 1),
        "train_cpu_s": [round(c, 1) for c in train_cpu],
    }


# Fine-tuning settings tried on guinevere, chosen per held-out user by leave-one-user-out over the
# other two users alone (train on one, test on the other, both ways); listed cheapest first, the
# first of equals wins. "scratch" is the network trained on guinevere alone, as in the guinevere part.
FT_GRID = (
    {"init": "scratch", "epochs": 150, "lr": 3e-3},
    {"init": "shrec", "epochs": 50, "lr": 1e-3},
    {"init": "shrec", "epochs": 50, "lr": 3e-3},
    {"init": "shrec", "epochs": 150, "lr": 1e-3},
    {"init": "shrec", "epochs": 150, "lr": 3e-3},
)
# With --pose: the network with and without its fourth stream (the landmarks: orientation), from
# scratch or pre-trained on SHREC'17 with that stream.
FT_GRID_POSE = (
    {"init": "scratch", "epochs": 150, "lr": 3e-3, "pose": False},
    {"init": "scratch", "epochs": 150, "lr": 3e-3, "pose": True},
    {"init": "shrec", "epochs": 50, "lr": 1e-3, "pose": True},
    {"init": "shrec", "epochs": 150, "lr": 1e-3, "pose": True},
)


def _accuracy(model, data, idx):
    top, ms = timed_queries(model, [data.tracks[i] for i in idx])
    truth = np.array([model.classes.index(data.labels[i]) for i in idx])
    return int((top == truth).sum()), len(idx), ms


def guinevere_finetuned(net_kw, log=print):
    """guinevere, a user never trained on: the network pre-trained on the whole SHREC'17 train split
    (14 classes) and fine-tuned on the two other users, the setting chosen on those two alone."""
    tracks, labels28, users = shrec_tracks(28)
    labels14 = [l.rsplit("_", 1)[0] for l in labels28]
    c0 = time.process_time()
    pre = dynamicnet.train(tracks, labels14, users, dynamicnet.NetOptions(**net_kw), calibrate=False)
    pre_cpu = time.process_time() - c0
    log(f"  pre-trained on SHREC'17 ({len(tracks)} sequences, 14 classes) in {pre_cpu:.0f} s CPU")
    data = load_dynamic(scan(DATA / "guinevere"))
    people = sorted(set(data.users))

    grid = FT_GRID_POSE if net_kw.get("pose") else FT_GRID

    def fit(idx, cfg):
        part = data.subset(idx)
        kw = {**net_kw, "epochs": cfg["epochs"], "lr": cfg["lr"], "pose": cfg.get("pose", False)}
        init = pre if cfg["init"] == "shrec" else None
        return dynamicnet.train(
            part.tracks, part.labels, part.users, dynamicnet.NetOptions(**kw), calibrate=False, init=init
        )

    by_user, chosen, inner_all, right, n, ms_all = {}, {}, {}, 0, 0, []
    for u in people:
        rest = [p for p in people if p != u]
        inner = []
        for cfg in grid:
            r = m = 0
            for a in rest:
                tr = [i for i, x in enumerate(data.users) if x == a]
                te = [i for i, x in enumerate(data.users) if x in rest and x != a]
                k, nn_, _ = _accuracy(fit(tr, cfg), data, te)
                r, m = r + k, m + nn_
            inner.append(r / m)
            log(f"  held out {u}: inner {cfg} {r / m:.1%}")
        best = int(np.argmax(inner))  # the first of equals
        cfg = grid[best]
        tr = [i for i, x in enumerate(data.users) if x != u]
        te = [i for i, x in enumerate(data.users) if x == u]
        k, m, ms = _accuracy(fit(tr, cfg), data, te)
        by_user[u], chosen[u], inner_all[u] = round(k / m, 4), cfg, [round(a, 4) for a in inner]
        right, n = right + k, n + m
        ms_all.append(ms)
        log(f"  guinevere user {u}: {k / m:.1%} of {m} with {cfg} (chosen on users {', '.join(rest)})")
    log(f"guinevere, a user never trained on, pre-trained on SHREC'17 and fine-tuned: {right / n:.1%}")
    return {
        "guinevere_ft_accuracy": round(right / n, 4),
        "guinevere_ft_user_accuracy": by_user,
        "guinevere_ft_chosen": chosen,
        "guinevere_ft_inner_accuracy": inner_all,
        "guinevere_ft_grid": list(grid),
        "guinevere_ft_pretrain_cpu_s": round(pre_cpu, 1),
        "guinevere_ft_ms_per_query_p50": round(float(np.median(np.concatenate(ms_all))), 3),
    }


def latency(net_kw, sizes=(), queries: int = 300) -> dict:
    """ms a query, batch of 1, one thread, from the track to the class: the live path (landmarks,
    resampling and the folded network, NetModel.predict) and, in the same run for comparison, the torch
    path it replaced (window_points, plain, the traced and frozen network), in wall and CPU time; and
    the live path of an ensemble of each size in ``sizes`` (its members stacked in one FoldedNet), with,
    for the largest, its members run one FoldedNet after another (what stacking saves)."""
    from cpuref import python_ns

    files = scan(DATA / "shrec17")[::6][:queries]
    tracks = [track_of(load_any(f.path)[0]) for f in files]
    o = dynamicnet.NetOptions(**net_kw)

    def model_of(n):
        nets = [dynamicnet.DDNet(14, o.filters, o.hidden, o.dropout, o.pose).eval() for _ in range(n)]
        net = nets[0] if n == 1 else dynamicnet.Ensemble(nets).eval()
        return dynamicnet.NetModel(replace(o, members=n), [str(i) for i in range(14)], net)

    m = model_of(o.members)
    net = dynamicnet.members_of(m.net)[0]
    x = torch.zeros(1, o.frames, dynamicnet.N_POINTS, 3)
    with torch.inference_mode():
        frozen = torch.jit.freeze(torch.jit.trace(net, x))

    def torch_path(tr):
        q = dynamicnet.plain(*dynamicnet.window_points(tr), o.frames)
        with torch.inference_mode():
            logits = frozen(torch.as_tensor(q[None], dtype=torch.float32)).numpy().astype(float)
        return m._answer(logits, 0.0)  # the same probabilities and labels as predict's

    paths = {"live": lambda tr: m.predict([tr]), "torch": torch_path}
    for n in sizes:
        paths[f"live_{n}"] = (lambda e: lambda tr: e.predict([tr]))(model_of(n))
    if sizes and max(sizes) > 1:
        big = max(sizes)
        singles = [dynamicnet.FoldedNet(x) for x in dynamicnet.members_of(model_of(big).net)]

        def one_after_another(tr):
            q = dynamicnet.query_window(tr, o.frames)
            with dynamicnet.one_thread():
                logits = np.mean([f(q) for f in singles], 0).astype(float)
            return m._answer(logits[None], 0.0)

        paths[f"loop_{big}"] = one_after_another
    for f in paths.values():
        for tr in tracks[:10]:
            f(tr)
    times = {k: ([], []) for k in paths}
    for tr in tracks:  # the two paths interleaved: the same load for both
        for k, f in paths.items():
            w0, c0 = time.perf_counter(), time.process_time()
            f(tr)
            times[k][0].append((time.perf_counter() - w0) * 1e3)
            times[k][1].append((time.process_time() - c0) * 1e3)
    wall, cpu = times["live"]
    res = dict(
        latency_ms_wall_p50=round(float(np.median(wall)), 3),
        latency_ms_wall_p95=round(float(np.percentile(wall, 95)), 3),
        latency_ms_cpu_p50=round(float(np.median(cpu)), 3),
        latency_ms_cpu_mean=round(float(np.mean(cpu)), 3),
        latency_torch_path_ms_cpu_p50=round(float(np.median(times["torch"][1])), 3),
        latency_members=o.members,
        latency_ms_cpu_p50_by_members={
            k.split("_")[1]: round(float(np.median(v[1])), 3) for k, v in times.items() if k.startswith("live_")
        },
        latency_ms_wall_p50_by_members={
            k.split("_")[1]: round(float(np.median(v[0])), 3) for k, v in times.items() if k.startswith("live_")
        },
        **{
            f"latency_ms_cpu_p50_{k}_members_one_after_another": round(float(np.median(v[1])), 3)
            for k, v in ((k.split("_")[1], v) for k, v in times.items() if k.startswith("loop_"))
        },
        latency_queries=len(tracks),
        latency_frames=o.frames,
        latency_filters=o.filters,
        python_loop_ns=python_ns(),
    )
    print(
        f"one window, batch of 1, one thread: wall p50 {res['latency_ms_wall_p50']:.2f} ms, CPU p50 "
        f"{res['latency_ms_cpu_p50']:.2f} ms, CPU mean {res['latency_ms_cpu_mean']:.2f} ms (the torch path "
        f"it replaced: CPU p50 {res['latency_torch_path_ms_cpu_p50']:.2f} ms); a Python loop step "
        f"{res['python_loop_ns']} ns"
    )
    if sizes:
        print(f"by ensemble size, CPU p50 ms: {res['latency_ms_cpu_p50_by_members']}")
    return res


def main():
    ap = bench_parser(__doc__)
    ap.add_argument("--parts", default="net14,net28,dtw,promp,guinevere")
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--only-folds", help="run only these fold indices (comma-separated), e.g. for a quick look")
    ap.add_argument("--epochs", type=int, help="net epochs (default: NetOptions')")
    ap.add_argument("--filters", type=int, help="net width (default: NetOptions')")
    ap.add_argument("--frames", type=int, help="instants a window is resampled to (default: NetOptions')")
    ap.add_argument("--pose", action="store_true", help="the net's fourth stream, the landmarks (orientation)")
    ap.add_argument("--members", type=int, help="net: ensemble size trained (default: NetOptions')")
    ap.add_argument(
        "--candidates",
        default="1,3,5",
        help="net: ensemble sizes reported from the first N of the --members trained, and timed by latency",
    )
    ap.add_argument("--guinevere-epochs", type=int, default=150)
    args = ap.parse_args()
    if args.quick:  # the live query's cost on a few windows: no training, no dataset pass
        args.parts, args.candidates = "latency", "1"
    torch.set_num_threads(1)
    parts = args.parts.split(",")
    net_kw = {k: getattr(args, k) for k in ("epochs", "filters", "frames", "pose", "members") if getattr(args, k)}
    sizes = [int(k) for k in args.candidates.split(",")] if args.candidates else []
    t0 = time.perf_counter()
    out = {
        "net_parameters_14": dynamicnet.parameter_count(
            dynamicnet.DDNet(14, net_kw.get("filters", 16), pose=net_kw.get("pose", False))
        ),
        "net_options": {k: v for k, v in dynamicnet.NetOptions(**net_kw).__dict__.items()},
    }
    if any(p in parts for p in ("net14", "net28", "dtw", "promp")):
        tracks, labels28, users = shrec_tracks(28)
        labels14 = [l.rsplit("_", 1)[0] for l in labels28]
        groups = subject_folds(users, args.folds)
        names = list(range(len(groups)))
        if args.only_folds:
            names = [int(i) for i in args.only_folds.split(",")]
            groups = [groups[i] for i in names]
        out["folds"] = [[int(s.split("_")[1]) for s in g] for g in groups]
        out["fold_index"] = names
        print(f"SHREC'17 train split: {len(tracks)} sequences, {len(set(users))} subjects, folds {out['folds']}")
        for part, kind, labels in (
            ("net14", "net", labels14),
            ("net28", "net", labels28),
            ("dtw", "knn", labels14),
            ("promp", "promp", labels14),
        ):
            if part in parts:
                r = cross_validate(
                    kind, tracks, labels, users, groups, net_kw, lambda s: print(s, flush=True), names, sizes
                )
                print(
                    f"{part}: {r['accuracy']:.1%} (folds sd {r['fold_sd']:.1%}), {r['ms_per_query_p50']:.2f} ms "
                    f"per query p50, {r['train_s_mean']:.0f} s to train a fold",
                    flush=True,
                )
                out.update({f"{part}_{k}": v for k, v in r.items()})
    if "latency" in parts:
        out.update(latency(net_kw, sizes, 20 if args.quick else 300))
    if "guinevere" in parts:
        data = load_dynamic(scan(DATA / "guinevere"))
        o = dynamicnet.NetOptions(**{**net_kw, "epochs": args.guinevere_epochs})
        right, n, accs, ms_all, fit_acc, recall, confused = 0, 0, {}, [], {}, {}, {}
        for u in sorted(set(data.users)):
            tr = [i for i, x in enumerate(data.users) if x != u]
            te = [i for i, x in enumerate(data.users) if x == u]
            part = data.subset(tr)
            m = dynamicnet.train(part.tracks, part.labels, part.users, o, calibrate=False)
            own, _ = timed_queries(m, part.tracks)
            fit_acc[u] = round(float(np.mean([m.classes[k] == c for k, c in zip(own, part.labels)])), 4)
            top, ms = timed_queries(m, [data.tracks[i] for i in te])
            truth = np.array([m.classes.index(data.labels[i]) for i in te])
            for k, t in zip(top, truth):  # what the held-out users' gestures were taken for
                r = recall.setdefault(m.classes[t], [0, 0])
                r[0], r[1] = r[0] + int(k == t), r[1] + 1
                if k != t:
                    pair = f"{m.classes[t]} -> {m.classes[k]}"
                    confused[pair] = confused.get(pair, 0) + 1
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
            guinevere_net_pose=bool(args.pose),
            guinevere_net_training_users_accuracy=fit_acc,
            guinevere_net_recall={c: f"{r}/{k}" for c, (r, k) in sorted(recall.items())},
            guinevere_net_confusions=dict(sorted(confused.items(), key=lambda x: -x[1])[:12]),
            guinevere_dtw_anchor=0.924,
        )
        print(f"guinevere leave-one-user-out, net: {right / n:.1%} (DTW 1-NN: 92.4%)")
    if "guinevere_ft" in parts:
        out.update(guinevere_finetuned(net_kw, lambda s: print(s, flush=True)))
    out["bench_s"] = round(time.perf_counter() - t0, 1)
    emit(
        "shrec",
        out,
        args,
        goals={
            "net14_accuracy": ">= 0.95 (official test split)",
            "net28_accuracy": ">= 0.92",
            "latency_ms_cpu_p50": "<= 2",
            "guinevere_net_accuracy": "DTW 1-NN: 0.924",
        },
    )


if __name__ == "__main__":
    main()
