"""Endless, blocking and giant input files against every loader: memory, time and exit code of each.

Each case makes one hostile file (a link to /dev/zero or /dev/urandom, a FIFO nobody writes,
a sparse giant of holes) where a command reads it, then runs that command in a child process
under a 1 GB address-space limit and a 10 s deadline; the child's peak RSS comes from
``wait4``. Goal: every case exits 2 (``record --recover`` reports a journal it cannot read
with 1, its code for "some journal failed") within 10 s, under 1 GB.

    python bench/hostile_files.py            # every case
    python bench/hostile_files.py --quick    # three cases
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchlib import bench_parser, emit

ROOT = Path(__file__).resolve().parents[1]
LIMIT_BYTES = 2**30  # RLIMIT_AS of each child: the goal is under 1 GB of memory
DEADLINE_S = 10.0  # the goal
KILL_S = 60.0  # a child still running then is killed and counted as a hang
SKELETON = " ".join(["0.1"] * 66) + "\n"


def _link(target: str):
    def make(path: Path) -> None:
        path.symlink_to(target)

    return make


def _fifo(path: Path) -> None:
    os.mkfifo(path)


def _sparse(size: int):
    def make(path: Path) -> None:
        with open(path, "wb") as fh:
            fh.truncate(size)

    return make


def _shrec(d: Path, listing=None, skeleton=None) -> Path:
    """A SHREC'17 folder of one sequence, its listing or skeleton file made hostile."""
    seq = d / "shrec" / "gesture_1" / "finger_1" / "subject_1" / "essai_1"
    seq.mkdir(parents=True)
    lst, skel = d / "shrec" / "train_gestures.txt", seq / "skeletons_world.txt"
    (listing or (lambda p: p.write_text("1 1 1 1 1 1 3\n")))(lst)
    (skeleton or (lambda p: p.write_text(SKELETON * 3)))(skel)
    return skel


def _sealed_card(path: Path) -> None:
    """A card that passes every check before the weights are read (its weights checksum is never met)."""
    from gesturefsm.recognize import modelcard

    card = {"format": "gesturefsm-static-model", "version": 2, "classes": ["a"], "weights_sha256": "0" * 64}
    path.write_text(json.dumps(modelcard.seal(card)))


def _model(d: Path, card=None, weights=None) -> Path:
    """A model folder whose card or weights file is made hostile (the other one a plain file)."""
    m = d / "model"
    m.mkdir()
    (card or _sealed_card)(m / "card.json")
    (weights or (lambda p: p.write_bytes(b"\0" * 64)))(m / "weights.safetensors")
    return m


def _behaviour(d: Path, scene: str) -> Path:
    text = (ROOT / "behaviours" / "thesis.yaml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith(("scene:", "gestures:"))]
    b = d / "b.yaml"
    b.write_text(f"scene: {scene}\ngestures: {ROOT}/gestures/thesis.yaml\n" + "\n".join(lines) + "\n")
    return b


def _file_case(name: str, make):
    """``replay --file`` of a file ``name`` made by ``make``."""

    def setup(d: Path) -> list[str]:
        make(d / name)
        return ["replay", "--file", str(d / name)]

    return setup


def _yaml_case(make):
    def setup(d: Path) -> list[str]:
        make(d / "b.yaml")
        return ["check", str(d / "b.yaml")]

    return setup


CASES = {
    "npz_dev_zero": _file_case("r.npz", _link("/dev/zero")),
    "npz_dev_urandom": _file_case("r.npz", _link("/dev/urandom")),
    "npz_fifo": _file_case("r.npz", _fifo),
    "npz_sparse_4gb": _file_case("r.npz", _sparse(4 * 2**30)),
    "leapjs_dev_zero": _file_case("r.json", _link("/dev/zero")),
    "leapjs_fifo": _file_case("r.json", _fifo),
    "leapjs_sparse_1gb": _file_case("r.json", _sparse(2**30)),
    "yaml_fifo": _yaml_case(_fifo),
    "yaml_dev_zero": _yaml_case(_link("/dev/zero")),
    "scene_dev_zero": lambda d: ["check", str(_behaviour(d, "/dev/zero"))],
    "scene_fifo": lambda d: (_fifo(d / "s.yaml"), ["check", str(_behaviour(d, str(d / "s.yaml")))])[1],
    "shrec_listing_sparse_512mb": lambda d: ["replay", "--file", str(_shrec(d, listing=_sparse(512 * 2**20)))],
    "shrec_listing_fifo": lambda d: ["replay", "--file", str(_shrec(d, listing=_fifo))],
    "shrec_skeleton_dev_zero": lambda d: ["replay", "--file", str(_shrec(d, skeleton=_link("/dev/zero")))],
    "shrec_skeleton_sparse_1gb": lambda d: ["replay", "--file", str(_shrec(d, skeleton=_sparse(2**30)))],
    "shrec_skeleton_fifo": lambda d: ["replay", "--file", str(_shrec(d, skeleton=_fifo))],
    "card_dev_zero": lambda d: ["recognize", "--model", str(_model(d, card=_link("/dev/zero")))],
    "card_fifo": lambda d: ["recognize", "--model", str(_model(d, card=_fifo))],
    "weights_dev_zero": lambda d: ["recognize", "--model", str(_model(d, weights=_link("/dev/zero")))],
    "weights_fifo": lambda d: ["recognize", "--model", str(_model(d, weights=_fifo))],
    "weights_sparse_4gb": lambda d: ["recognize", "--model", str(_model(d, weights=_sparse(4 * 2**30)))],
    "journal_dev_zero": lambda d: (
        (d / "u").mkdir(),
        _link("/dev/zero")(d / "u" / "r.npz.part"),
        ["record", "--recover", str(d), "--json"],
    )[2],
    "journal_sparse_4gb": lambda d: (
        (d / "u").mkdir(),
        _sparse(4 * 2**30)(d / "u" / "r.npz.part"),
        ["record", "--recover", str(d), "--json"],
    )[2],
    # not hostile: what `recognize --model` takes to refuse a plain bad card (interpreter, torch's import)
    "baseline_model_refused": lambda d: ["recognize", "--model", str(_model(d, weights=_fifo).parent / "none")],
}
QUICK = ("npz_dev_zero", "npz_fifo", "shrec_listing_sparse_512mb")


def _journal_case(frames: int):
    """``record --recover`` of a journal of ``frames`` frames in chunks of 100, left as a crash leaves it."""

    def make(tmp: Path) -> list[str]:
        from gesturefsm.hand.frame import Frame
        from gesturefsm.hand.recording import RecordingWriter
        from gesturefsm.hand.synthetic import SyntheticHand, Variability

        src = list(SyntheticHand([{"pose": "point", "hold": 1.0}], Variability(seed=1)))
        w = RecordingWriter(tmp / "u" / "long-1.npz", chunk_frames=100, user="u", label="point")
        w.extend(Frame(k * 0.01, src[k % len(src)].hands, k, False, "point") for k in range(frames))
        w.flush()
        w._fh.close()  # no close(): the journal stays, as after a kill
        return ["record", "--recover", str(tmp)]

    return make


# a short journal (the interpreter, its imports and one chunk) and a long one: what the long one
# costs beyond the short is what recovery holds of the journal (goal: chunks, not the file)
RECOVER_CASES = {"recover_short": _journal_case(1_000), "recover_long": _journal_case(300_000)}


def _limit() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT_BYTES, LIMIT_BYTES))


def run_case(name: str) -> dict:
    """Run one case in a child under the memory limit: its exit code, wall time, peak RSS, last line."""
    with tempfile.TemporaryDirectory() as tmp:
        argv = {**CASES, **RECOVER_CASES}[name](Path(tmp))
        journal_mb = sum(p.stat().st_size for p in Path(tmp).rglob("*.part")) / 2**20
        env = {**os.environ, "OMP_NUM_THREADS": "1"}
        err = Path(tmp) / "stderr"
        t0 = time.perf_counter()
        with open(err, "wb") as fh:
            child = subprocess.Popen(
                [sys.executable, "-m", "gesturefsm.cli", *argv],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=fh,
                preexec_fn=_limit,
                env=env,
                cwd=tmp,
            )
            timed_out = False
            while True:
                pid, status, usage = os.wait4(child.pid, os.WNOHANG)
                if pid:
                    break
                if time.perf_counter() - t0 > KILL_S:
                    child.kill()
                    pid, status, usage = os.wait4(child.pid, 0)
                    timed_out = True
                    break
                time.sleep(0.01)
        wall = time.perf_counter() - t0
        lines = err.read_text(errors="replace").strip().splitlines()
        return {
            "exit": os.waitstatus_to_exitcode(status),
            "wall_s": round(wall, 2),
            "max_rss_mb": round(usage.ru_maxrss / 1024, 1),
            "timed_out": timed_out,
            "stderr_lines": len(lines),
            "message": (lines[-1] if lines else "").replace(tmp, "<tmp>")[:200],
            "journal_mb": round(journal_mb, 1),
        }


def main() -> None:
    """Run the cases and emit the figures."""
    ap = bench_parser(__doc__)
    args = ap.parse_args()
    names = QUICK if args.quick else tuple(CASES)
    results = {}
    for name in names:
        results[name] = r = run_case(name)
        print(json.dumps({name: r}), file=sys.stderr, flush=True)
    recovered = {} if args.quick else {name: run_case(name) for name in RECOVER_CASES}
    for name, r in recovered.items():
        print(json.dumps({name: r}), file=sys.stderr, flush=True)
    base = results.pop("baseline_model_refused", {}).get("wall_s")
    expected = {n: 1 if n.startswith("journal_") else 2 for n in results}
    model = [r["wall_s"] for n, r in results.items() if n.startswith(("card_", "weights_"))]
    figures = {
        "cases": len(results),
        "cases_ok": sum(
            r["exit"] == expected[n] and not r["timed_out"] and r["wall_s"] <= DEADLINE_S and r["max_rss_mb"] < 1024
            for n, r in results.items()
        ),
        "worst_wall_s": max(r["wall_s"] for r in results.values()),
        "worst_max_rss_mb": max(r["max_rss_mb"] for r in results.values()),
        "one_line_errors": sum(r["stderr_lines"] == 1 for r in results.values()),
        "baseline_model_cli_s": base,
        "worst_model_case_over_baseline_s": round(max(model) - base, 2) if model and base else None,
        "per_case": results,
    }
    if recovered:
        short, long = recovered["recover_short"], recovered["recover_long"]
        figures["recover_long_journal_mb"] = long["journal_mb"]
        figures["recover_long_exit"] = long["exit"]
        figures["recover_rss_beyond_short_mb"] = round(long["max_rss_mb"] - short["max_rss_mb"], 1)
    emit(
        "hostile_files",
        figures,
        args,
        goals={
            "cases_ok": f"== {len(results)}",
            "worst_wall_s": f"<= {DEADLINE_S:g}",
            "worst_max_rss_mb": "< 1024",
            "recover_long_exit": "== 0",
            "recover_rss_beyond_short_mb": "<= 32",
        },
        notes={
            "worst_wall_s": "the interpreter and imports starting: the refusal itself takes microseconds "
            "(the model cases are refused before torch is imported)",
            "cases_ok": "exit 2 for every case; record --recover exits 1 when a journal cannot be read",
            "recover_rss_beyond_short_mb": "peak memory of recovering 300,000 frames over that of 1,000: "
            "what recovery holds of a journal beyond one chunk and its buffers",
        },
    )


if __name__ == "__main__":
    main()
