"""Choosing the static rules' thresholds on real hands, leave one user out (issue 15).

    python bench/rules_louo.py [--gestures gestures/thesis.yaml] [--passes 2]

For each of the 18 shared mmhgr users in turn, the thresholds of the gesture file
(min_confidence, the open/touch latches, every ``when``) are chosen by coordinate
descent on the other 17 users and scored on the one left out. The objective is the
issue's goals at once: frame accuracy with examples/labels/mmhgr.yaml, minus the
amount by which false grab / point (frames of poses mapped to none) exceed 1%,
open_hand recall on open palms (five, palm) falls short of 95% and grab recall on
fists short of 90% (no issue goal, but a fist read as none drops the box). A candidate that
makes any of the synthetic hand's held poses worse than the file's (10 seeded
people; as a stream, so each latch is judged where its hysteresis could leave it)
is refused, so the synthetic figures do not pay for the real ones. The last fold-free line is the file chosen on all 18 users.

Pinch is not in the objective: mmhgr's ``ok`` is the thesis's pinch (the OK sign)
and the label map calls it none; we report pinch on ``ok`` apart from the other
none poses rather than teach the rules to miss a real OK sign.
The last line is JSON.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from pathlib import Path

import numpy as np

from gesturefsm.hand.dataset import load_label_map, scan
from gesturefsm.hand.features import I_CONF
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.synthetic import SyntheticHand, Variability
from gesturefsm.recognize.rules.deterministic import StaticRules
from gesturefsm.recognize.evaluate import prepare
from gesturefsm.recognize.rules.gestureset import load_gestures, parse_gestures
from gesturefsm.recognize.rules.tune import _grid, get_value, label, set_value, thresholds

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data"
OPEN_PALMS = ("five", "palm")
FALSE_GOAL, OPEN_GOAL = 0.01, 0.95
GRAB_GOAL = 0.90  # not an issue goal, but a fist read as none lets go of the box: the loop needs it
MIN_CONFIDENCE_FLOOR = 0.1  # below this a tracked hand is noise: the rules must be able to say unknown


def mmhgr_frames(label_map: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(features (N, F), truth, dataset label, user) of every right-hand frame of shared mmhgr."""
    files = scan(DATA / "mmhgr")
    data = prepare(files, {}, {f.label for f in files})
    rows, labels, users = [], [], []
    for d in data:
        for _, processed, _, _ in d.frames:
            pf = processed.get("right")
            if pf is not None:
                rows.append(pf.values)
                labels.append(d.file.label)
                users.append(d.file.user)
    labels = np.array(labels)
    truth = np.array([label_map.get(lab, lab) for lab in labels])
    return np.array(rows), truth, labels, np.array(users)


def synthetic_frames(seeds: int = 10, every: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Features and labels of the synthetic hand's held poses (every ``every``-th frame)."""
    rows, labels = [], []
    for seed in range(seeds):
        for i, st in enumerate(HandPipeline().run(SyntheticHand(variability=Variability(seed=seed)))):
            pf = st.processed.get("right")
            if pf is not None and st.frame.label is not None and i % every == 0:
                rows.append(pf.values)
                labels.append(st.frame.label)
    return np.array(rows), np.array(labels)


def predict(raw: dict, x: np.ndarray, file: str = "<rules>") -> np.ndarray:
    """Each independent frame's selected gesture (``none``, ``unknown`` included): the latches
    of a frame with no history are value against ``on``; a gesture is on when none of its
    literals is violated; the first one on wins."""
    gs = parse_gestures(raw, file)
    rules = StaticRules(gs)
    state = (rules.sign * x[:, rules.idx] >= rules.on).astype(np.float32)
    violated = (1.0 - state) @ rules.need_true.T.astype(np.float32) + state @ rules.need_false.T.astype(np.float32)
    on = violated < 0.5
    first = np.where(on.any(1), on.argmax(1), len(rules.names))
    names = np.array(list(rules.names) + ["none", "unknown"])
    return names[np.where(x[:, I_CONF] >= gs.min_confidence, first, len(rules.names) + 1)]


def scores(pred: np.ndarray, truth: np.ndarray, labels: np.ndarray) -> dict:
    """The issue's figures for one set of predictions."""
    none = truth == "none"
    ok = labels == "ok"
    palms = np.isin(labels, OPEN_PALMS)
    out = {
        "accuracy": float((pred == truth).mean()),
        "open_hand_recall": float((pred[palms] == "open_hand").mean()) if palms.any() else None,
        "unknown": float((pred == "unknown").mean()),
        "grab_recall": float((pred[truth == "grab"] == "grab").mean()) if (truth == "grab").any() else None,
    }
    for g in ("grab", "pinch", "point"):
        out[f"false_{g}"] = float((pred[none] == g).mean()) if none.any() else 0.0
    out["false_pinch_not_ok"] = float((pred[none & ~ok] == "pinch").mean()) if (none & ~ok).any() else 0.0
    out["pinch_on_ok"] = float((pred[ok] == "pinch").mean()) if ok.any() else None
    return out


def objective(s: dict) -> float:
    """Accuracy, less what the false-fire and open-palm goals miss by (each counts double)."""
    miss = sum(max(0.0, s[f"false_{g}"] - FALSE_GOAL) for g in ("grab", "point"))
    miss += max(0.0, OPEN_GOAL - (s["open_hand_recall"] or 0.0))
    miss += max(0.0, GRAB_GOAL - (s["grab_recall"] or 0.0))
    return s["accuracy"] - 2.0 * miss


class _Fast:
    """The rules of one gesture file over fixed frames, with thresholds changed in place: each
    threshold of the file is traced once to the latches it sets, so a candidate costs a
    comparison of arrays, not a parse."""

    def __init__(self, raw: dict, x: np.ndarray):
        gs = parse_gestures(raw, "<rules>")
        self.rules = rules = StaticRules(gs)
        self.u = rules.sign * x[:, rules.idx]
        self.conf = x[:, I_CONF]
        self.nt = rules.need_true.T.astype(np.float32)
        self.nf = rules.need_false.T.astype(np.float32)
        self.names = np.array(list(rules.names) + ["none", "unknown"])
        self.latches: dict[tuple, np.ndarray] = {}
        for path in thresholds(raw):
            if path == ("min_confidence",):
                continue
            probe = copy.deepcopy(raw)
            set_value(probe, path, float(get_value(raw, path)) + 0.0123)
            self.latches[path] = np.flatnonzero(StaticRules(parse_gestures(probe, "<rules>")).on != rules.on)

    def predict(self, on: np.ndarray, min_confidence: float, off: np.ndarray | None = None) -> np.ndarray:
        """With ``off``: what a stream of such frames is sure to show whatever each latch's history
        (a latch may still be on down to ``off``): needed-on latches at ``on``, needed-off ones at ``off``."""
        state = (self.u >= on).astype(np.float32)
        sticky = state if off is None else (self.u >= off).astype(np.float32)
        violated = (1.0 - state) @ self.nt + sticky @ self.nf
        live = violated < 0.5
        n = len(self.rules.names)
        first = np.where(live.any(1), live.argmax(1), n)
        return self.names[np.where(self.conf >= min_confidence, first, n + 1)]


def choose(raw: dict, x, truth, labels, syn_x, syn_truth, passes: int = 2) -> tuple[dict, float]:
    """Coordinate descent of every threshold on (x, truth); refuses synthetic regressions."""
    raw = copy.deepcopy(raw)
    fast, syn = _Fast(raw, x), _Fast(raw, syn_x)
    on, off = fast.rules.on.copy(), fast.rules.off.copy()
    conf = float(raw.get("min_confidence", 0.3))
    # the synthetic hand is a stream: judge it where the hysteresis could leave any latch, per pose
    names = sorted(set(syn_truth))

    def syn_recall(c_on, c_off, c_conf):
        p = syn.predict(c_on, c_conf, c_off)
        return np.array([(p[syn_truth == n] == n).mean() for n in names])

    syn_floor = syn_recall(on, off, conf) - 0.002
    best = objective(scores(fast.predict(on, conf), truth, labels))
    for _ in range(passes):
        improved = False
        for path in thresholds(raw):
            current = get_value(raw, path) if path[0] in raw else None
            for v in _grid(path, current if current is not None else 0.0):
                if v == current or (path == ("min_confidence",) and v < MIN_CONFIDENCE_FLOOR):
                    continue
                c_on, c_off, c_conf = on, off, conf
                if path == ("min_confidence",):
                    c_conf = float(v)
                else:
                    c_on, c_off = on.copy(), off.copy()
                    idx = fast.latches[path]
                    shift = fast.rules.sign[idx] * v - on[idx]  # the band keeps its width, as set_value
                    c_on[idx] += shift
                    c_off[idx] += shift
                sc = objective(scores(fast.predict(c_on, c_conf), truth, labels))
                if sc > best + 1e-9 and (syn_recall(c_on, c_off, c_conf) >= syn_floor).all():
                    best, on, off, conf, improved = sc, c_on, c_off, c_conf, True
                    set_value(raw, path, v)
                    current = v
        if not improved:
            break
    parse_gestures(raw, "<rules>")  # the chosen file is one the checker accepts
    return raw, best


def louo(raw: dict, x, truth, labels, users, syn_x, syn_truth, passes: int) -> dict:
    """Per held-out user: the untuned file's figures and those of thresholds chosen on the others."""
    pred_untuned = predict(raw, x)
    pred_chosen = np.empty_like(pred_untuned)
    for u in sorted(set(users)):
        test = users == u
        chosen, _ = choose(raw, x[~test], truth[~test], labels[~test], syn_x, syn_truth, passes)
        pred_chosen[test] = predict(chosen, x[test])
        print(
            f"  {u}: untuned {(pred_untuned[test] == truth[test]).mean():.1%}, "
            f"chosen on the other users {(pred_chosen[test] == truth[test]).mean():.1%}",
            file=sys.stderr,
        )
    per_user = {
        u: {
            "untuned": round(float((pred_untuned[users == u] == truth[users == u]).mean()), 4),
            "chosen": round(float((pred_chosen[users == u] == truth[users == u]).mean()), 4),
        }
        for u in sorted(set(users))
    }
    return {
        "untuned": scores(pred_untuned, truth, labels),
        "louo": scores(pred_chosen, truth, labels),
        "per_user": per_user,
    }


def one_file(path: str, args, x, truth, labels, users, syn_x, syn_truth) -> dict:
    """Leave-one-user-out figures of one gesture file's structure, and its thresholds chosen on all."""
    gs = load_gestures(path)
    out: dict = {}
    print(path, file=sys.stderr)
    if not args.no_folds:
        out.update(louo(gs.raw, x, truth, labels, users, syn_x, syn_truth, args.passes))
        for k in ("untuned", "louo"):
            s = out[k]
            print(
                f"{k}: accuracy {s['accuracy']:.1%}, open_hand recall {s['open_hand_recall']:.1%}, grab recall "
                f"{s['grab_recall']:.1%}, false grab {s['false_grab']:.1%} point {s['false_point']:.1%} pinch "
                f"{s['false_pinch']:.1%} (not ok {s['false_pinch_not_ok']:.1%}), unknown {s['unknown']:.1%}",
                file=sys.stderr,
            )
    chosen, _ = choose(gs.raw, x, truth, labels, syn_x, syn_truth, args.passes)
    changes = {
        label(chosen, p): (get_value(gs.raw, p) if p[0] in gs.raw else None, get_value(chosen, p))
        for p in thresholds(chosen)
        if (get_value(gs.raw, p) if p[0] in gs.raw else None) != get_value(chosen, p)
    }
    print(f"chosen on all 18 users: {changes}", file=sys.stderr)
    out["chosen_on_all"] = changes
    out["chosen_on_all_scores"] = scores(predict(chosen, x), truth, labels)
    if args.out:
        import yaml

        from gesturefsm.yamlio import strip_lines

        dest = Path(args.out) if len(args.gestures) == 1 else Path(args.out) / Path(path).name
        dest.write_text(yaml.safe_dump(strip_lines(chosen), sort_keys=False))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--gestures",
        nargs="+",
        default=[str(ROOT / "gestures" / "thesis.yaml")],
        help="gesture files (rule structures) to compare, each by leave one user out",
    )
    ap.add_argument("--passes", type=int, default=2)
    ap.add_argument("--no-folds", action="store_true", help="only choose on all 18 users")
    ap.add_argument(
        "--out",
        help="write the gesture file chosen on all 18 users here (YAML; a folder when several files are compared)",
    )
    args = ap.parse_args()
    label_map = load_label_map(ROOT / "examples" / "labels" / "mmhgr.yaml")
    x, truth, labels, users = mmhgr_frames(label_map)
    syn_x, syn_truth = synthetic_frames()
    out = {}
    for path in args.gestures:
        out[path] = one_file(path, args, x, truth, labels, users, syn_x, syn_truth)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
