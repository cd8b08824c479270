"""The hand stage: replay, record, recognize and features over any source."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from gesturefsm.errors import ConfigError
from gesturefsm.cli.common import (
    EXIT_FAILED,
    EXIT_OK,
    command,
    count,
    emit,
    filter_factory,
    add_observe_arg,
    observer_specs,
    open_output,
    open_source,
    output_file,
    output_folder,
    source_spec,
)


def _camera_counts(src):
    """A camera source's images captured, detected and dropped (:class:`ShotCounts`), else None."""
    from gesturefsm.hand.detector_thread import ShotCounts

    counts = getattr(src, "counts", None)
    return counts if isinstance(counts, ShotCounts) else None


def cmd_replay(args) -> int:
    """Run the hand stage over a source and report what came through."""
    from gesturefsm.hand.pipeline import HandPipeline

    rrd = _rerun(args, "replay")
    src = open_source(args)
    pipe = HandPipeline(filter_factory=filter_factory(args, src))
    sides = {"left": 0, "right": 0}
    labels: dict[str, int] = {}
    t_first = t_last = None
    wall0 = time.perf_counter()
    with src:
        for step in pipe.run(src):
            if rrd is not None:
                rrd.frame(step.frame.timestamp, step.processed, camera=step.frame)
            for side in step.processed:
                sides[side] += 1
            if step.frame.label:
                labels[step.frame.label] = labels.get(step.frame.label, 0) + 1
            if not step.frame.independent:
                t_first = step.frame.timestamp if t_first is None else t_first
                t_last = step.frame.timestamp
    wall = time.perf_counter() - wall0
    if rrd is not None:
        print(rrd.finish(), file=sys.stderr)
    stats = pipe.stats()
    sim_s = (t_last - t_first) if t_first is not None else 0.0
    out = {
        "source": type(src).__name__,
        **stats,
        "hand_frames": sides,
        "labels": labels,
        "sim_s": round(sim_s, 3),
        "wall_s": round(wall, 3),
        "frames_per_s": round(stats["frames_in"] / wall, 1) if wall > 0 else None,
    }
    skipped = ", ".join(f"{k} {v}" for k, v in stats["skipped"].items()) or "none"
    human = (
        f"{out['source']}: {stats['frames_in']} frames ({sim_s:.1f} s) in {wall:.2f} s wall, "
        f"{out['frames_per_s']} frames/s\n"
        f"  hands: right {sides['right']}, left {sides['left']}; skipped: {skipped}; "
        f"hand id changes {stats['hand_changes']}, low-confidence hands {stats['low_confidence_hands']}"
    )
    if labels:
        human += "\n  labels: " + ", ".join(f"{k} {v}" for k, v in sorted(labels.items()))
    camera = _camera_counts(src)
    if camera:
        out["camera"] = camera.as_dict()
        human += f"\n  camera: {camera.text()}"
    emit(args, human, out)
    return EXIT_OK


def _rerun(args, what: str, gestures=None):
    """The Rerun recorder of ``--rerun OUT.rrd`` (None without the flag), checked before the source
    opens: an observer of the hand stage alone, told each frame."""
    specs = observer_specs(args)
    if not specs:
        return None
    from gesturefsm.observers import ObservedRun, open_observer
    from gesturefsm.hand.source import is_camera

    camera = is_camera(source_spec(args).name)
    return open_observer(
        specs[0], ObservedRun(f"{what} {args.file or args.source}", gestures=list(gestures or []), camera=camera)
    )


def cmd_record(args) -> int:
    """Write synthetic performances as native recordings ``OUT/<user>/<label>-<rep>.npz``."""
    from gesturefsm.hand.recording import EXT, save_recording
    from gesturefsm.hand.scripts import load_script
    from gesturefsm.hand.poses import POSE_NAMES
    from gesturefsm.hand.synthetic import DYNAMIC_NAMES, SyntheticHand, Variability

    if args.recover:
        return _recover(args)
    if args.reps < 1:
        raise ConfigError(f"--reps must be at least 1, got {args.reps}", "--reps")
    if not args.out:
        raise ConfigError("record needs --out DIR (or --recover DIR)", "--out")
    out = output_folder(str(Path(args.out) / args.user), "--out")
    written = []
    if args.source != "synthetic" or args.file:
        return _record_source(args)
    if args.script:
        steps, var = load_script(args.script)
        label = args.label or Path(args.script).stem
        jobs = [(label, rep, steps, var) for rep in range(1, args.reps + 1)]
    else:
        jobs = []
        for rep in range(1, args.reps + 1):
            for name in POSE_NAMES:
                jobs.append((name, rep, [{"pose": name, "hold": 1.5}], {}))
            for name in DYNAMIC_NAMES:
                jobs.append((name, rep, [{"gesture": name}], {}))
    for i, (label, rep, steps, var) in enumerate(jobs):
        seed = args.seed * 100003 + i
        src = SyntheticHand(steps, Variability(**{**var, "seed": seed}), args.script or "<default>")
        path = out / f"{label}-{rep}{EXT}"
        save_recording(
            path,
            src,
            overwrite=args.overwrite,
            user=args.user,
            label=label,
            rep=rep,
            rate_hz=src.rate_hz,
            source="synthetic",
            seed=seed,
        )
        written.append(str(path))
    emit(args, f"wrote {len(written)} recordings to {out}", {"written": len(written), "dir": str(out)})
    return EXIT_OK


def cmd_recognize(args) -> int:
    """One JSON line per source frame: what the recognizer selects, what is on, the events."""
    from gesturefsm.hand.pipeline import HandPipeline
    from gesturefsm.recognize.factory import recognizer_for_model_dir
    from gesturefsm.recognize.rules.gestureset import load_gestures
    from gesturefsm.recognize.trace import TraceSummary, trace

    to_file = args.jsonl not in (None, "-")
    if to_file:  # a bad path before any work; opened (emptied) only once the inputs are good
        output_file(args.jsonl, "--jsonl")
    gs = load_gestures(args.gestures)
    recognizer = recognizer_for_model_dir(gs, args.model)
    rrd = _rerun(args, "recognize", gs.names)
    if rrd is not None:
        from gesturefsm.observers.rerun_recording import RecordingRecognizer

        recognizer = RecordingRecognizer(recognizer, rrd)
    src = open_source(args)
    pipe = HandPipeline(filter_factory=filter_factory(args, src))
    summary = TraceSummary()
    out = open_output(args.jsonl, "--jsonl") if to_file else sys.stdout
    try:
        with src:
            frames = recognizer.frames(src) if rrd is not None else src
            for tr in trace(frames, recognizer, pipe, args.side):
                summary.add(tr)
                out.write(json.dumps(tr.as_dict()) + "\n")
    finally:
        if to_file:
            out.close()
        if rrd is not None:
            print(rrd.finish(), file=sys.stderr)
    print(f"{type(src).__name__}: {summary.text()}", file=sys.stderr)
    camera = _camera_counts(src)
    if camera:
        print(f"  camera: {camera.text()}", file=sys.stderr)
    if args.json:
        extra = {"camera": camera.as_dict()} if camera else {}
        print(json.dumps({"source": type(src).__name__, **summary.as_dict(), **pipe.stats(), **extra}))
    return EXIT_OK


def _record_source(args) -> int:
    """One recording of what a source delivers (a video file whole, a live source for --seconds)
    as ``OUT/<user>/<label>-<rep>.npz``, at the next free repetition (nothing is overwritten)."""
    from dataclasses import asdict

    from gesturefsm.hand.recording import EXT, RecordingWriter
    from gesturefsm.ui.live import next_rep

    if not args.label:
        raise ConfigError("recording a source needs --label NAME (e.g. wave or swipe#palm)", "--label")
    src = open_source(args)
    name = type(src).__name__
    folder = Path(args.out) / args.user
    rep = next_rep(Path(args.out), args.user, args.label)
    meta = {
        "user": args.user,
        "label": args.label,
        "rep": rep,
        "rate_hz": getattr(src, "rate_hz", 100.0),
        "source": name,
    }
    if hasattr(src, "camera"):
        cam = asdict(src.camera)
        cam["box_center"] = [float(v) for v in cam["box_center"]]
        meta["camera"] = cam
    if getattr(src, "path", None) is not None:
        meta["file"] = str(src.path)
    # frames go to the journal as they come, as the synthetic and dashboard recorders write them:
    # a crash or Ctrl-C keeps every chunk on disk (record --recover), at most a second is lost
    n = hands = 0
    with RecordingWriter(folder / f"{args.label}-{rep}{EXT}", **meta) as writer, src:
        live = getattr(src, "live", False)  # a device runs until --seconds; files end by themselves
        t0 = None
        for f in src:
            writer.add(f)
            n, hands = n + 1, hands + bool(f.hands)
            t0 = f.timestamp if t0 is None else t0
            if live and f.timestamp - t0 >= args.seconds:
                break
    path = writer.path
    emit(
        args,
        f"recorded {n} frames ({hands} with a hand) from {name} -> {path}",
        {"written": 1, "path": str(path), "frames": n, "hand_frames": hands},
    )
    return EXIT_OK


def _recover(args) -> int:
    """``record --recover DIR``: every half-written recording made whole from its complete chunks."""
    from gesturefsm.hand.recording import recover

    done = recover(args.recover, overwrite=args.overwrite)
    lines = []
    for d in done:
        if "error" in d:
            lines.append(d["error"])  # it names the .part
            continue
        line = f"{d['path']}: recovered {d['frames']} frames ({d['chunks']} chunks), lost {d['frames_lost']} frames"
        if d["part_kept"]:
            line += f" ({d['chunks_lost']} chunks, {d['lost_bytes']} bytes); kept {d['part']}: delete it when done"
            lines += [line] + [f"  {p}" for p in d["problems"]]
        else:
            lines.append(line)
    emit(args, "\n".join(lines) or f"no half-written recordings under {args.recover}", {"recovered": done})
    return EXIT_OK if all("error" not in d for d in done) else EXIT_FAILED


def cmd_features(args) -> int:
    """List feature names, or write a recording's processed frames as CSV."""
    from gesturefsm.hand.features import FEATURE_NAMES
    from gesturefsm.hand.featuresets import AUTHOR_V1_NAMES, author_v1
    from gesturefsm.hand.pipeline import HandPipeline

    if args.names or not (args.file or args.source != "synthetic" or args.script):
        names = AUTHOR_V1_NAMES if args.set == "author_v1" else FEATURE_NAMES
        emit(args, "\n".join(names), {"features": list(names)})
        return EXIT_OK
    if args.csv:  # a bad path before any work; opened (emptied) only once the frames are read
        output_file(args.csv, "--csv")
    src = open_source(args)
    pipe = HandPipeline(filter_factory=filter_factory(args, src))
    rows, times = [], []
    with src:
        for step in pipe.run(src):
            pf = step.processed.get(args.side)
            if pf is not None:
                rows.append(pf.values)
                times.append(pf.t)
    x = np.array(rows).reshape(-1, len(FEATURE_NAMES))
    names = FEATURE_NAMES
    if args.set == "author_v1":
        x, names = author_v1(x), AUTHOR_V1_NAMES
    dest = open_output(args.csv, "--csv") if args.csv else sys.stdout
    try:
        dest.write("t," + ",".join(names) + "\n")
        for t, row in zip(times, x):
            dest.write(f"{t!r}," + ",".join(repr(float(v)) for v in row) + "\n")
    finally:
        if args.csv:
            dest.close()
    if args.json:
        print(json.dumps({"rows": len(x), "features": len(names)}))
    return EXIT_OK


def register(sub) -> None:
    """Add this module's commands to the ``gesturefsm`` parser."""
    r = command(
        sub,
        "replay",
        "run the hand stage over a source and summarise it",
        "Run the hand stage (filters, features) over a source and summarise it: frames, hands, dropped "
        "frames and why, the gestures the synthetic hand performed.",
        [
            "gesturefsm replay --source synthetic --seed 3 --json",
            "gesturefsm replay ../shared/data/guinevere/01/tap-1.json",
            "gesturefsm replay run.npz --realtime --filter one-euro:min_cutoff=1,beta=5",
            "gesturefsm replay ../shared/data/guinevere/01/tap-1.json --rerun tap.rrd",
        ],
        source=True,
    )
    r.add_argument("recording", nargs="?", help="shorthand for --file RECORDING")
    r.add_argument("--rerun", metavar="OUT.rrd", help="the hands, frame by frame, for Rerun (gesturefsm view)")
    add_observe_arg(r)
    r.set_defaults(func=cmd_replay)

    rec = command(
        sub,
        "record",
        "record synthetic performances, a video or a live source into a dataset folder",
        "Record into a dataset folder DIR/<user>/<label>-<rep>.npz: every shipped gesture performed by "
        "the synthetic hand, a --script, a video, or a live source for --seconds. Recordings are written "
        "in flushed chunks; --recover makes half-written ones whole.",
        [
            "gesturefsm record --source synthetic --out data/ --user me --reps 3",
            "gesturefsm record --script my_script.yaml --label wave --out data/",
            "gesturefsm record --recover data/",
        ],
        source=True,
    )
    rec.add_argument("--out", help="dataset folder (DIR/<user>/<label>-<rep>.npz); required unless --recover")
    rec.add_argument("--user", default="synthetic_00")
    rec.add_argument("--label", help="label of a --script recording (default: the script's name)")
    rec.add_argument(
        "--reps",
        type=count(1),
        default=3,
        help="repetitions of each gesture (default: %(default)s, so one --script writes LABEL-1, -2, -3)",
    )
    rec.add_argument("--seconds", type=float, default=5.0, help="how long to record a live source (webcam, leap)")
    rec.add_argument("--overwrite", action="store_true", help="replace recordings that already exist")
    rec.add_argument(
        "--recover",
        metavar="DIR",
        help="make every half-written recording (*.npz.part) under DIR whole from its complete chunks",
    )
    rec.set_defaults(func=cmd_record)

    rz = command(
        sub,
        "recognize",
        "one JSON line per source frame: the selected gesture, what is on, events",
        "Run any source through the hand stage and a recognizer and write one JSON line per frame: "
        "{frame, t, hand, selected, on, events}. The summary goes to stderr (--json: also a JSON "
        "object as the last stdout line).",
        [
            "gesturefsm recognize --source video --file ../shared/data/video/hand.mp4",
            "gesturefsm recognize ../shared/data/guinevere/01/tap-1.json --jsonl tap.jsonl --json",
            "gesturefsm recognize --source webcam --model gp/",
        ],
        source=True,
    )
    rz.add_argument("recording", nargs="?", help="shorthand for --file RECORDING")
    rz.add_argument("--gestures", help="gesture file (default: the shipped gestures/thesis.yaml)")
    rz.add_argument("--model", help="a trained static or dynamic model folder in place of the rules")
    rz.add_argument("--side", choices=["left", "right"], default="right", help="whose selection to report")
    rz.add_argument("--jsonl", metavar="OUT", help="write the per-frame lines here instead of stdout")
    rz.add_argument("--rerun", metavar="OUT.rrd", help="the hands and gesture series for Rerun (gesturefsm view)")
    add_observe_arg(rz)
    rz.set_defaults(func=cmd_recognize)

    f = command(
        sub,
        "features",
        "list feature names or dump processed frames as CSV",
        "List the feature names a gesture file can use, or write the processed frames of a source as CSV "
        "(one row per frame and hand).",
        [
            "gesturefsm features --names",
            "gesturefsm features ../shared/data/mmhgr/user_01/five.json --set author_v1 --csv five.csv",
        ],
        source=True,
    )
    f.add_argument("recording", nargs="?", help="shorthand for --file RECORDING")
    f.add_argument("--names", action="store_true", help="only list the feature names")
    f.add_argument("--set", choices=["full", "author_v1"], default="full")
    f.add_argument("--side", choices=["left", "right"], default="right")
    f.add_argument("--csv", help="write CSV here instead of stdout")
    f.set_defaults(func=cmd_features)
