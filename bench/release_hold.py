"""How long a grab must be gone before it ends (settings.release_s), chosen leaving one user out.

    python bench/release_hold.py [--seeds 4] [--model DIR] [--users ...] [--quick]

Every shared mmhgr user's recorded fists (examples/labels/mmhgr_hands.yaml) carry an
imaginary box: a synthetic palm, palm down as the tasks hold it, closes, carries for
6 s and opens (that user's open palms). The frames go through the hand stage and the
recognizer (the shipped rules, or ``--model``) in 10 ms ticks, as in the live loop,
and the recognizer's events are replayed through the machine's Debouncer with each
release_s of a grid. Per run:

- dropped: the grab's offset reached the machine while the fist was still held;
- no grab: the fist was never read as grab long enough to start the carry;
- release latency: from the first frame of the opening hand to the offset.

The rule: the smallest release_s with which at least 95% of the training users'
carries (that start) keep their box, capped at 1 s. Leave one user out: the
rule is run 18 times without the user it is scored on; the shipped default is its
choice on all 18 users. The last line is JSON.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from benchlib import bench_parser, emit

from gesturefsm.hand.handbank import load_banks
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.hand.synthetic import SyntheticHand, Variability
from gesturefsm.machine.safety import Debouncer
from gesturefsm.recognize.factory import make_recognizer
from gesturefsm.recognize.rules.gestureset import load_gestures

ROOT = Path(__file__).resolve().parents[1]
MMHGR = ROOT / ".." / "shared" / "data" / "mmhgr"
HANDS_LABELS = ROOT / "examples" / "labels" / "mmhgr_hands.yaml"
GRID = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0)
TICK = 0.01
KEEP = 0.95
CARRY = [
    {"pose": "open_hand", "hold": 0.8},
    {"pose": "grab", "hold": 0.6},
    {"move": [0.08, 0.24, 0.04], "duration": 2.0},
    {"move": [-0.08, 0.20, -0.04], "duration": 2.0},
    {"pose": "grab", "hold": 1.4},
    {"pose": "open_hand", "hold": 1.5},
]


def stream(bank, seed: int, model: str | None) -> tuple[list, float]:
    """(per tick: (t, events, tops)) of one carry, and when the hand starts to open."""
    rec = make_recognizer(load_gestures(), model)
    hand = SyntheticHand(CARRY, Variability(seed=seed), bank=bank)
    pipe = HandPipeline()
    frames = list(hand)
    last_grab = max(f.timestamp for f in frames if f.label == "grab")
    opening = min(f.timestamp for f in frames if f.timestamp > last_grab)
    ticks, i = [], 0
    t = TICK
    while i < len(frames):
        events, tops = [], {}
        while i < len(frames) and frames[i].timestamp <= t:
            hs = pipe.step(frames[i])
            if hs is not None:
                for side, r in rec.update(frames[i].timestamp, hs.processed, pipe.memory).items():
                    events += r.events
                    tops[side] = r.top
            i += 1
        ticks.append((t, events, tops))
        t += TICK
    return ticks, opening


def replay(ticks: list, opening: float, release_s: float) -> dict:
    """What the machine would have seen of the grab with this release_s."""
    deb = Debouncer(0.1, release_s, {("right", "grab")})
    start = drop = end = None
    for t, events, tops in ticks:
        for e in deb(events, tops, t):
            if e.gesture != "grab":
                continue
            if e.kind == "onset" and start is None and t < opening:
                start = t
            elif e.kind == "offset" and start is not None and end is None:
                if t < opening:
                    drop = drop if drop is not None else t
                else:
                    end = t
    return {
        "started": start is not None,
        "dropped": drop is not None,
        "latency_s": None if end is None else end - opening,
    }


def choose(runs: dict, users: list[str]) -> float:
    """The smallest release_s keeping >= 95% of the started carries of ``users`` (else the grid's largest)."""
    for r in GRID:
        got = [x for u in users for x in runs[u][r] if x["started"]]
        if got and np.mean([not x["dropped"] for x in got]) >= KEEP:
            return r
    return GRID[-1]


def main() -> int:
    ap = bench_parser(__doc__)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--model", help="a learned static model folder instead of the rules")
    ap.add_argument("--users", help="only these users (comma-separated)")
    args = ap.parse_args()
    if args.quick:
        args.seeds, args.users = 1, args.users or "user_01,user_02"
    banks = {b.name: b for b in load_banks(MMHGR, HANDS_LABELS)}
    users = args.users.split(",") if args.users else sorted(banks)
    runs: dict = {}
    for u in users:
        runs[u] = {r: [] for r in GRID}
        for seed in range(args.seeds):
            ticks, opening = stream(banks[u], seed, args.model)
            for r in GRID:
                runs[u][r].append(replay(ticks, opening, r))
        print(
            u,
            " ".join(
                f"{r:g}:{sum(x['dropped'] for x in runs[u][r])}/{sum(x['started'] for x in runs[u][r])}" for r in GRID
            ),
            file=sys.stderr,
        )
    curve = {}
    for r in GRID:
        got = [x for u in users for x in runs[u][r] if x["started"]]
        lat = [x["latency_s"] for x in got if x["latency_s"] is not None]
        curve[f"{r:g}"] = {
            "kept": round(float(np.mean([not x["dropped"] for x in got])), 4) if got else None,
            "latency_s_median": round(float(np.median(lat)), 3) if lat else None,
        }
    louo = {u: choose(runs, [v for v in users if v != u]) for u in users}
    held = [x for u in users for x in runs[u][louo[u]] if x["started"]]
    shipped = choose(runs, users)
    figures = {
        "release_s_chosen_all_users": shipped,
        "release_s_louo": louo,
        "louo_kept_rate": round(float(np.mean([not x["dropped"] for x in held])), 4),
        "louo_started_rate": round(float(np.mean([x["started"] for u in users for x in runs[u][louo[u]]])), 4),
        "louo_latency_s_median": round(
            float(np.median([x["latency_s"] for x in held if x["latency_s"] is not None])), 3
        ),
        "curve": curve,
        "runs_per_user": args.seeds,
        "model": args.model or "rules",
    }
    for r, c in curve.items():
        print(
            f"release_s {r}: carries kept {c['kept']}, median release latency {c['latency_s_median']} s",
            file=sys.stderr,
        )
    emit("release_hold", figures, args, goals={"louo_kept_rate": ">= 0.95"})
    return 0


if __name__ == "__main__":
    sys.exit(main())
