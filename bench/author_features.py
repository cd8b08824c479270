"""The author's own 57 features (shared/data/author-features): train on its train split,
print test accuracy (the author's network: 99.64%; the split leaks frames of one
recording to both sides, so this is a sanity check, not generalisation).

    python bench/author_features.py [--quick]

The last line is JSON.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
from benchlib import bench_parser, emit

from gesturefsm.recognize.static.learned import BNNClassifier, GPClassifier, ece

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "author-features"


def main() -> int:
    args = bench_parser(__doc__).parse_args()
    torch.set_num_threads(1)
    z = np.load(DATA / "common_gestures.npz")
    names = json.loads((DATA / "common_gestures.json").read_text())["gestures"]
    xtr, ytr, xte, yte = z["X_train"], z["y_train"].astype(int), z["X_test"], z["y_test"].astype(int)
    if args.quick:
        xtr, ytr, xte, yte = xtr[::50], ytr[::50], xte[::50], yte[::50]
    mean, std = xtr.mean(0), xtr.std(0) + 1e-6
    figures = {"author_accuracy": 0.9964}
    for kind, cls in (("gp", GPClassifier), ("bnn", BNNClassifier)):
        m = cls(xtr.shape[1], len(names))
        t0 = time.perf_counter()
        m.fit((xtr - mean) / std, ytr, seed=0)
        train_s = time.perf_counter() - t0
        p, _, _ = m.predict((xte - mean) / std)
        acc = float((p.argmax(1) == yte).mean())
        figures[kind] = {"accuracy": round(acc, 4), "ece": round(ece(p, yte), 4), "train_s": round(train_s, 1)}
        print(
            f"{kind}: test accuracy {acc:.2%} (the author's network: 99.64%), ECE {figures[kind]['ece']}, "
            f"trained in {train_s:.1f} s on {len(xtr)} frames"
        )
    emit(
        "author_features",
        figures,
        args,
        goals={"gp.accuracy": "author's network: 0.9964", "bnn.accuracy": "author's network: 0.9964"},
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
