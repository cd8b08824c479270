"""guinevere, a user never trained on: exact-DTW 1-NN and the landmark network, combined.

    python bench/guinevere_ensemble.py [--epochs 150] [--channels default|nested] [--quick]

The members, fixed before any run: DTW 1-NN as ``gesturefsm train dynamic`` makes it
(Options(): the default trajectory channels, exact banded DTW, k = 1, its margin
calibration) and the landmark network with the pose stream (NetOptions(pose=True),
150 epochs from scratch, as ``bench/shrec.py --parts guinevere --pose``; calibrated
as the CLI trains it). Honest caveats carried over: the default DTW channels and the
pose stream were both designed on these three users' leave-one-user-out folds
(README), so neither member is free of them; only the combination is chosen here.

The rule, written down before the run (recognize/dynamic/ensemble.py, ``choose_weight``):
for each held-out guinevere user u, the ensemble is trained as ``gesturefsm train
dynamic --method ensemble`` trains it, on the other two users alone:
1. nested leave-one-user-out over those two: both members trained on one of them
   (as they train: calibrated), the other's recordings scored, both ways;
2. the kNN member's weight w from 0, 0.05, ..., 1 (the net's is 1 - w; 0 and 1 are
   either member alone) with the most accurate top class on those scores,
   p ∝ exp((w log max(p_knn, 1e-4) + (1 - w) log max(p_net, 1e-4)) / T); among equals
   the lower negative log-likelihood at its fitted temperature T, then w nearer 0.5;
   T fitted at the chosen w (it does not change the top class, only ``unknown``);
3. both members trained on the two users, combined with w and T, tested on u.
Nothing about u is looked at before its figure. Reported: the pooled and per-user
top-class accuracy of the ensemble and, for the very same member models, of each
member alone; the chosen weights and temperatures with the inner table; per-gesture
recall and the confusions; unknown rate at min_prob 0.5; and ms per query p50, each
query alone (batch of 1, one thread), the ensemble and each member. After the
figures, and marked as hindsight (not used for any choice): the outer accuracy every
weight of the grid would have given, to show how much the choice cost.
``--channels nested`` (added after the first run, the same rule otherwise): the kNN
member's channels are not the defaults (designed on these folds) but chosen for each
held-out user u, before the weight, from bench/dynamic_methods.py's five candidate
sets by leave-one-user-out over the two other users alone (kNN alone, the most
accurate set, the first listed among equals), as that bench's honest 92.4% row does.
Also after the figures, to say why: query by query, where each member is right or
wrong (either right: the ceiling of any choice between the two), and every query the
kNN member gets wrong with what the net answered; each member's unknown rate and ECE
by its own rule; and (added after the first run) the ECE and the share of top
probabilities under 0.5 at the chosen weight with T = 1, against the fitted T.
``--quick`` runs it on three gestures with a 2-epoch network (checks it runs only).
The last line is JSON; bench/results/guinevere_ensemble.json keeps it.
"""

import time
from pathlib import Path

import numpy as np
import torch
from benchlib import bench_parser, emit
from cpuref import python_ns
from dynamic_methods import CHANNEL_SETS  # its five candidate sets, in its order

from gesturefsm.hand.dataset import scan
from gesturefsm.recognize.dynamic import ensemble
from gesturefsm.recognize.dynamic import model as dynamicmodel
from gesturefsm.recognize.dynamic import net as dynamicnet
from gesturefsm.recognize.dynamic.data import load_dynamic
from gesturefsm.recognize.dynamic.trajectory import TrajectorySpec
from gesturefsm.recognize.static.learned import ece

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data" / "guinevere"


def timed(f, tracks):
    """(probabilities (N, C), labels, ms per query) with each query alone."""
    probs, labels, ms = [], [], []
    for tr in tracks:
        t0 = time.perf_counter()
        p = f([tr])
        ms.append((time.perf_counter() - t0) * 1e3)
        probs.append(p.probs[0])
        labels.append(p.labels[0])
    return np.array(probs), labels, np.array(ms)


def nested_channels(part):
    """(TrajectorySpec, name): the candidate set whose kNN is the most accurate by leave-one-user-out
    over ``part``'s users (the first listed among equals)."""
    acc = {}
    for name, ch in CHANNEL_SETS.items():
        r = n = 0
        for f in dynamicmodel.leave_one_user_out(part, TrajectorySpec(channels=ch), dynamicmodel.Options()):
            r += sum(f.model.classes[j] == part.labels[i] for j, i in zip(f.prediction.probs.argmax(1), f.test))
            n += len(f.test)
        acc[name] = r / n
    best = max(acc, key=acc.get)
    return TrajectorySpec(channels=CHANNEL_SETS[best]), best


def main():
    """Nested leave-one-user-out of the DTW + net ensemble on guinevere; the last line is JSON."""
    ap = bench_parser(__doc__)
    ap.add_argument("--epochs", type=int, default=150, help="the net member's epochs (guinevere's 150)")
    ap.add_argument("--channels", choices=["default", "nested"], default="default", help="the kNN member's channels")
    ap.add_argument(
        "--members", type=int, default=ensemble.NET_MEMBERS, help="networks averaged in the net member (default 1)"
    )
    args = ap.parse_args()
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    files = scan(DATA)
    if args.quick:  # three gestures, a network of two epochs
        keep = sorted({f.label for f in files})[:3]
        files = [f for f in files if f.label in keep]
        args.epochs = 2
    data = load_dynamic(files)
    people = sorted(set(data.users))
    print(f"guinevere: {len(data.tracks)} recordings, {len(set(data.labels))} gestures, users {', '.join(people)}")
    knn_opts = dynamicmodel.Options()
    net_opts = dynamicnet.NetOptions(pose=True, epochs=args.epochs, members=args.members)
    out = {
        "net_epochs": args.epochs,
        "net_pose": True,
        "net_members": args.members,
        "weight_grid": list(ensemble.WEIGHT_GRID),
    }
    kinds = ("ensemble", "knn", "net")
    right = {k: 0 for k in kinds}
    by_user = {k: {} for k in kinds}
    ms = {k: [] for k in kinds}
    chosen, inner, recall, confused, unknown, probs_all, truth_all = {}, {}, {}, {}, 0, [], []
    hindsight = {f"{w:.2f}": 0 for w in ensemble.WEIGHT_GRID}
    n = 0
    train_s = {}
    channels = {}
    out["channels"] = args.channels
    both = {"knn_right_net_wrong": 0, "knn_wrong_net_right": 0, "both_wrong": 0, "both_wrong_same_answer": 0}
    probs_t1 = []
    knn_errors, member_labels, member_probs = [], {"knn": [], "net": []}, {"knn": [], "net": []}
    for u in people:
        tr = [i for i, x in enumerate(data.users) if x != u]
        te = [i for i, x in enumerate(data.users) if x == u]
        part = data.subset(tr)
        c0 = time.process_time()
        spec = None
        if args.channels == "nested":
            spec, picked = nested_channels(part)
            channels[u] = picked
            print(f"  held out {u}: channels {picked} (chosen on the other two users)", flush=True)
        m = ensemble.train(
            part.tracks, part.labels, part.users, knn_opts, net_opts, log=lambda s: print(s, flush=True), knn_spec=spec
        )
        train_s[u] = round(time.process_time() - c0, 1)
        cal = m.card["calibration"]
        chosen[u] = {"knn_weight": cal["weight"], "temperature": round(cal["temperature"], 4)}
        inner[u] = {
            "accuracy": cal["heldout_accuracy"],
            "knn": cal["heldout_accuracy_knn"],
            "net": cal["heldout_accuracy_net"],
            "table": cal["table"],
        }
        q = [data.tracks[i] for i in te]
        truth = np.array([m.classes.index(data.labels[i]) for i in te])
        knn, net = m.members
        for _ in range(2):  # warm: the net folds itself on its first query
            m.predict(q[:1])
        pe, labels, ms_e = timed(m.predict, q)
        pk, lab_k, ms_k = timed(knn.predict, q)
        pn, lab_n, ms_n = timed(net.predict, q)
        ok_k, ok_n = pk.argmax(1) == truth, pn.argmax(1) == truth
        both["knn_right_net_wrong"] += int((ok_k & ~ok_n).sum())
        both["knn_wrong_net_right"] += int((~ok_k & ok_n).sum())
        both["both_wrong"] += int((~ok_k & ~ok_n).sum())
        both["both_wrong_same_answer"] += int((~ok_k & ~ok_n & (pk.argmax(1) == pn.argmax(1))).sum())
        for j in np.flatnonzero(~ok_k):
            knn_errors.append(
                f"{u} {m.classes[truth[j]]}: kNN {m.classes[pk[j].argmax()]}, net {m.classes[pn[j].argmax()]} "
                f"(net p(true) {pn[j, truth[j]]:.2f})"
            )
        for k, lab, pp in (("knn", lab_k, pk), ("net", lab_n, pn)):
            member_labels[k] += lab
            member_probs[k].append(pp)
        for k, p, t in (("ensemble", pe, ms_e), ("knn", pk, ms_k), ("net", pn, ms_n)):
            r = int((p.argmax(1) == truth).sum())
            right[k] += r
            by_user[k][u] = round(r / len(te), 4)
            ms[k].append(t)
        # the temperature's part (diagnostic, after the first run): the chosen weight at T = 1
        p1 = ensemble.softmax(ensemble.combine([pk, pn], m.opts.weights, m.opts.floor))
        probs_t1.append(p1)
        for w in ensemble.WEIGHT_GRID:  # hindsight only: reported, never chosen from
            z = ensemble.combine([pk, pn], [w, 1 - w], m.opts.floor)
            hindsight[f"{w:.2f}"] += int((z.argmax(1) == truth).sum())
        for a, b, bk, bn in zip(truth, pe.argmax(1), pk.argmax(1), pn.argmax(1)):
            r = recall.setdefault(m.classes[a], [0, 0, 0, 0])
            r[0], r[1], r[2], r[3] = r[0] + int(b == a), r[1] + int(bk == a), r[2] + int(bn == a), r[3] + 1
            if b != a:
                pair = f"{m.classes[a]} -> {m.classes[b]}"
                confused[pair] = confused.get(pair, 0) + 1
        unknown += sum(lab == "unknown" for lab in labels)
        probs_all.append(pe)
        truth_all.append(truth)
        n += len(te)
        print(
            f"guinevere user {u}: ensemble {by_user['ensemble'][u]:.1%}, kNN {by_user['knn'][u]:.1%}, "
            f"net {by_user['net'][u]:.1%} of {len(te)}; kNN weight {cal['weight']:.2f} (chosen on "
            f"{', '.join(p for p in people if p != u)}: inner {cal['heldout_accuracy']:.1%}, kNN "
            f"{cal['heldout_accuracy_knn']:.1%}, net {cal['heldout_accuracy_net']:.1%}); trained in "
            f"{train_s[u]:.0f} s CPU",
            flush=True,
        )
    acc = {k: round(right[k] / n, 4) for k in kinds}
    p50 = {k: round(float(np.median(np.concatenate(ms[k]))), 3) for k in kinds}
    probs_all, truth_all = np.vstack(probs_all), np.concatenate(truth_all)
    out.update(
        accuracy=acc["ensemble"],
        user_accuracy=by_user["ensemble"],
        knn_accuracy=acc["knn"],
        knn_user_accuracy=by_user["knn"],
        net_accuracy=acc["net"],
        net_user_accuracy=by_user["net"],
        chosen=chosen,
        inner=inner,
        ms_per_query_p50=p50["ensemble"],
        ms_per_query_p95=round(float(np.percentile(np.concatenate(ms["ensemble"]), 95)), 3),
        knn_ms_per_query_p50=p50["knn"],
        net_ms_per_query_p50=p50["net"],
        unknown_rate=round(unknown / n, 4),
        ece=round(float(ece(probs_all, truth_all)), 4),
        recall_ensemble_knn_net={c: f"{a}/{b}/{d} of {e}" for c, (a, b, d, e) in sorted(recall.items())},
        confusions=dict(sorted(confused.items(), key=lambda x: -x[1])[:12]),
        per_query=both,
        either_right_accuracy=round(1 - both["both_wrong"] / n, 4),
        knn_errors=knn_errors,
        knn_unknown_rate=round(float(np.mean([x == "unknown" for x in member_labels["knn"]])), 4),
        net_unknown_rate=round(float(np.mean([x == "unknown" for x in member_labels["net"]])), 4),
        ece_at_t1=round(float(ece(np.vstack(probs_t1), truth_all)), 4),
        under_min_prob_at_t=round(float((probs_all.max(1) < 0.5).mean()), 4),
        under_min_prob_at_t1=round(float((np.vstack(probs_t1).max(1) < 0.5).mean()), 4),
        knn_ece=round(float(ece(np.vstack(member_probs["knn"]), truth_all)), 4),
        net_ece=round(float(ece(np.vstack(member_probs["net"]), truth_all)), 4),
        hindsight_accuracy_by_knn_weight={w: round(v / n, 4) for w, v in hindsight.items()},
        train_cpu_s=train_s,
        channels_chosen=channels,
        queries=n,
        goal=0.93,
        python_loop_ns=python_ns(),
        bench_s=round(time.perf_counter() - t0, 1),
    )
    print(
        f"guinevere, a user never trained on: ensemble {acc['ensemble']:.1%} (kNN alone {acc['knn']:.1%}, "
        f"net alone {acc['net']:.1%}; goal 93%), {p50['ensemble']:.2f} ms a query p50 (kNN {p50['knn']:.2f}, "
        f"net {p50['net']:.2f})"
    )
    print(
        f"query by query: kNN right and net wrong {both['knn_right_net_wrong']}, kNN wrong and net right "
        f"{both['knn_wrong_net_right']}, both wrong {both['both_wrong']} ({both['both_wrong_same_answer']} with "
        f"the same answer); kNN's errors:\n  " + "\n  ".join(knn_errors)
    )
    emit("guinevere_ensemble", out, args, goals={"goal": ">= 0.93 on a user never trained on"})


if __name__ == "__main__":
    main()
