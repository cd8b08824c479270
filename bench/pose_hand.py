"""A learned static model that does not see the palm's orientation, left one user out.

    python bench/pose_hand.py [--features pose_v1,pose_hand] [--folds 18] [--labels 16|mapped] [--quick]

The variational GP (``train static``'s) on shared/data/mmhgr, each fold's users held
out (``--folds 18``: leave one user out), for each feature set: accuracy, ECE over
every held-out frame pooled (and the folds' mean), abstention at the default rule,
the confusions that cost most. ``--labels mapped`` scores the 6 classes of
examples/labels/mmhgr.yaml (what the loop uses) instead of the 16 poses.
The last line is JSON.
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import numpy as np
import torch
from benchlib import bench_parser, emit
from static_models import mean_of_folds, score

from gesturefsm.hand.dataset import load_label_map, scan
from gesturefsm.recognize.static import model as staticmodel
from gesturefsm.recognize.static.data import load_static

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data" / "mmhgr"
ORIENTATION_ONLY = (("palm", "palm_u", "palm_m"), ("up", "down"))


def main() -> int:
    ap = bench_parser(__doc__)
    ap.add_argument("--features", default="pose_v1,pose_hand")
    ap.add_argument("--folds", type=int, default=18)
    ap.add_argument(
        "--labels",
        default="16",
        help="16 (mmhgr's poses), mapped (examples/labels/mmhgr.yaml) or a label map file to "
        "train on (scored against both it and mmhgr.yaml)",
    )
    args = ap.parse_args()
    if args.quick:  # one fold of a sixth of the users, one feature set, a few epochs
        args.features, args.folds = args.features.split(",")[0], 6
    torch.set_num_threads(1)
    files = scan(DATA)
    figures: dict = {"folds": args.folds, "labels": args.labels}
    mapped_map = load_label_map(ROOT / "examples" / "labels" / "mmhgr.yaml")
    named = {"16": {}, "mapped": mapped_map}
    lmap = named[args.labels] if args.labels in named else load_label_map(args.labels)  # {} is falsy: no `or`
    for fs in args.features.split(","):
        data = load_static(files, {}, feature_set=fs)
        labels = [lmap.get(l, l) for l in data.labels]
        ua = np.array(data.users)
        users = sorted(set(data.users))
        rows, confused, per_user, mapped_hits = [], Counter(), {}, []
        for k in range(1 if args.quick else args.folds):
            held = users[k :: args.folds]
            te = np.isin(ua, held)
            m = staticmodel.train(
                data.x[~te],
                [l for l, t in zip(labels, te) if not t],
                "gp",
                feature_set=fs,
                epochs=2 if args.quick else None,
            )
            truth = [l for l, t in zip(labels, te) if t]
            r = score(m, data.x[te], truth)
            rows.append(r)
            pred = np.array(m.classes)[r["_pooled"][0].argmax(1)]
            confused.update((a, b) for a, b in zip(truth, pred) if a != b)
            mapped_truth = [mapped_map.get(l, l) for l, t in zip(data.labels, te) if t]
            mapped_hits += [a == b for a, b in zip(mapped_truth, pred)]
            per_user[",".join(held)] = round(r["accuracy"], 4)
            print(f"{fs} fold {k} ({','.join(held)}): {r['accuracy']:.1%}", file=sys.stderr)
        out = mean_of_folds(rows)
        p = np.vstack([r["_pooled"][0] for r in rows])
        truth = np.concatenate([r["_pooled"][1] for r in rows])
        out["accuracy_pooled"] = round(float((p.argmax(1) == truth).mean()), 4)
        # poses mmhgr tells apart by the palm's orientation alone, taken as one
        group = {c: next((g for g in ORIENTATION_ONLY if c in g), (c,))[0] for c in rows[0]["_pooled"][2]}
        names = rows[0]["_pooled"][2]
        out["accuracy_orientation_merged"] = round(
            float(np.mean([group[names[a]] == group[names[b]] for a, b in zip(p.argmax(1), truth)])), 4
        )
        if lmap and lmap is not mapped_map:
            out["accuracy_on_mmhgr_yaml"] = round(float(np.mean(mapped_hits)), 4)
        out["per_fold"] = per_user
        out["confusions"] = [f"{a}->{b}: {n}" for (a, b), n in confused.most_common(8)]
        figures[fs] = out
        print(f"{fs}: {out}", file=sys.stderr)
    emit("pose_hand", figures, args, goals={f"{fs}.accuracy_pooled": ">= 0.95" for fs in args.features.split(",")})
    return 0


if __name__ == "__main__":
    sys.exit(main())
