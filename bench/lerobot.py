"""What writing LeRobot episodes costs: pick_place's real-time factor with ``--lerobot`` against
the same run without it, in one process, runs alternating; the dataset's size per minute of
episode; and, where ``GESTUREFSM_LEROBOT_PYTHON`` names an interpreter with lerobot==0.4.4, whether
LeRobot's own reader opens every episode.

    python bench/lerobot.py [--pairs 3] [--quick]

Goal: the factor with ``--lerobot`` >= 0.7 of the one without. The last line is JSON.
"""

from __future__ import annotations

import json
import os
import statistics
import tempfile
from pathlib import Path

from benchlib import bench_parser, emit, require

require("av", "pyarrow")

from gesturefsm import shipped  # noqa: E402
from gesturefsm.observers import ObserverSpec  # noqa: E402
from gesturefsm.runs.runner import run  # noqa: E402
from gesturefsm.scenario.spec import load_scenario  # noqa: E402


def main() -> None:
    ap = bench_parser(__doc__)
    ap.add_argument("--pairs", type=int, default=3)
    args = ap.parse_args()
    pairs = 1 if args.quick else args.pairs
    task = "button" if args.quick else "pick_place"
    ratios, with_rtf, without_rtf, sim_s = [], [], [], 0.0
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "ds"
        for k in range(pairs):
            sc = load_scenario(shipped.scenario(task))
            plain = run(sc, seed=k)
            sc = load_scenario(shipped.scenario(task))
            spec = ObserverSpec("lerobot", str(root), {"task": sc.description})
            written = run(sc, seed=k, observers=[spec])
            a, b = plain.sim_s / plain.wall_s, written.sim_s / written.wall_s
            without_rtf.append(a)
            with_rtf.append(b)
            ratios.append(b / a)
            sim_s += written.sim_s
            print(f"pair {k}: {a:.1f}x without, {b:.1f}x with --lerobot", flush=True)
        size_mb = sum(p.stat().st_size for p in root.rglob("*") if p.is_file()) / 2**20
        info = json.loads((root / "meta" / "info.json").read_text())
        read = None
        lerobot = os.environ.get("GESTUREFSM_LEROBOT_PYTHON")
        if lerobot:
            from gesturefsm.observers.lerobot_dataset import read_with_lerobot

            read = read_with_lerobot(lerobot, root)["episodes"] == info["total_episodes"]
    figures = {
        "runs": pairs,
        "realtime_factor_without": round(statistics.median(without_rtf), 2),
        "realtime_factor_with_lerobot": round(statistics.median(with_rtf), 2),
        "rtf_ratio_median": round(statistics.median(ratios), 3),
        "episodes_written": info["total_episodes"],
        "dataset_mb_per_episode_minute": round(size_mb / (sim_s / 60.0), 2),
        "read_by_lerobot": read,
    }
    emit(
        "lerobot",
        figures,
        args,
        goals={"rtf_ratio_median": ">= 0.7"},
        notes={
            "rtf_ratio_median": "the scene drawn offscreen (pybullet's TinyRenderer) at 30 fps, 320x240, and AV1-encoded",
        }
        | ({"read_by_lerobot": "not tried: no GESTUREFSM_LEROBOT_PYTHON"} if read is None else {}),
    )


if __name__ == "__main__":
    main()
