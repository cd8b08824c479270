"""``gesturefsm <command>``: one entry point for every stage.

Conventions: ``--json`` prints one JSON object as the last line of stdout; exit 0
success, 1 a check or scenario failed, 2 bad input or usage with one line
``file:line: message`` on stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from gesturefsm.errors import ConfigError, GesturefsmError, OptionError
from gesturefsm.registry import did_you_mean

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
DESCRIPTION = """Drive a robot arm with hand gestures: hand sources -> features -> recognizers ->
a behaviour state machine -> a simulated KUKA iiwa.

start here:
  gesturefsm run pick_place                    the main job: a simulated operator picks and places a box
  gesturefsm examples                          the shipped scenarios, each run by name
  gesturefsm dashboard                         the live demo in the terminal (1-4 pages, ? help)
  gesturefsm recognize --source webcam         what the recognizer sees in your camera, frame by frame
  gesturefsm check FILE_OR_FOLDER ...          validate YAML files and model folders
every command: gesturefsm COMMAND --help; --json prints one JSON object on stdout.
exit codes: 0 ok, 1 a check or scenario failed, 2 bad input or usage (one line on stderr)."""


def _emit(args, human: str, obj: dict) -> None:
    """Human text, and with ``--json`` the one JSON object: then stdout holds only the JSON
    (pipe it into jq) and the human text goes to stderr."""
    as_json = getattr(args, "json", False)
    if human:
        print(human, file=sys.stderr if as_json else sys.stdout)
    if as_json:
        print(json.dumps(obj))


class _Parser(argparse.ArgumentParser):
    """argparse with our one-line usage errors (``gesturefsm run: --seed: must be >= 0, got -5``)."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: {message}\n")


def count(minimum: int):
    """An argparse type: an integer of at least ``minimum``."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {v}")
        return v
    parse.__name__ = f"count>={minimum}"
    return parse


# -- sources ------------------------------------------------------------------

SOURCE_CHOICES = ("synthetic", "replay", "leap", "video", "webcam")


def _add_source_args(p: argparse.ArgumentParser, default: str = "synthetic") -> None:
    p.add_argument("--source", default=default, metavar="SOURCE",
                   help="where frames come from: synthetic, replay, leap, video (--file), "
                        "webcam[:INDEX] (default: %(default)s)")
    p.add_argument("--file", help="recording to replay (native .npz or leapjs .json), or a video file")
    p.add_argument("--script", help="synthetic hand script (YAML); default: every shipped gesture")
    p.add_argument("--seed", type=count(0), default=0, help="human-variability seed of the synthetic hand")
    p.add_argument("--realtime", action="store_true", help="pace frames at their recorded timing")
    p.add_argument("--filter", help="position filter, e.g. one-euro:min_cutoff=1,beta=5, or none "
                                    "(camera sources filter by default)")
    _add_camera_args(p)


def _add_camera_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("camera sources (video, webcam; docs/camera.md)")
    g.add_argument("--placement", choices=["desk", "above"], default="desk",
                   help="desk: in front of the user, facing them (default); above: looking down")
    g.add_argument("--mirrored", action="store_true", help="the images are a mirrored (selfie) view")
    g.add_argument("--hand-size", type=float, default=None, metavar="M",
                   help="your wrist to middle-finger knuckle in metres, for depth (default: an average adult's)")
    g.add_argument("--hfov", type=float, default=None, metavar="DEG", help="the camera's horizontal field of view")
    g.add_argument("--camera-width", type=int, default=640, metavar="PX",
                   help="images are scaled to this width before detection (0: as recorded)")
    g.add_argument("--mp-model", metavar="FILE", help="a MediaPipe hand_landmarker.task (for mediapipe wheels "
                                                      "without the bundled legacy model)")


def _source_name(args) -> tuple[str, int | None]:
    name, _, arg = (args.source or "synthetic").partition(":")
    if name not in SOURCE_CHOICES:

        hint = did_you_mean(name, SOURCE_CHOICES)
        raise ConfigError(f"unknown source {name!r}{hint} (known: {', '.join(SOURCE_CHOICES)})", "--source")
    if arg and name != "webcam":
        raise ConfigError(f"only webcam takes an index (webcam:1), got {args.source!r}", "--source")
    try:
        index = int(arg) if arg else None
    except ValueError:
        raise ConfigError(f"webcam index must be a number, got {arg!r}", "--source") from None
    return name, index


def camera_config(args):
    """The camera geometry the command line declares."""
    from gesturefsm.hand.camera import CameraConfig

    kw = {"placement": getattr(args, "placement", "desk"), "mirrored": bool(getattr(args, "mirrored", False))}
    if getattr(args, "hand_size", None) is not None:
        kw["hand_size_m"] = args.hand_size
    if getattr(args, "hfov", None) is not None:
        kw["hfov_deg"] = args.hfov
    return CameraConfig(**kw)


def _synthetic(args):
    from gesturefsm.hand.scripts import load_script
    from gesturefsm.hand.synthetic import SyntheticHand, Variability

    if args.script:
        steps, var = load_script(args.script)
        return SyntheticHand(steps, Variability(**{"seed": args.seed, **var}), args.script)
    return SyntheticHand(variability=Variability(seed=args.seed))


def _file_source(file: str) -> str:
    """The source a file given alone asks for: a video by its suffix, else a recording to replay."""
    from gesturefsm.hand.video import VIDEO_SUFFIXES

    return "video" if Path(file).suffix.lower() in VIDEO_SUFFIXES else "replay"


def open_source(args, reconnect: bool = False):
    """The source the command line asks for."""
    name, index = _source_name(args)
    if name == "synthetic" and args.file:
        name = _file_source(args.file)
    if name == "video":
        if not args.file:
            raise ConfigError("--source video needs --file VIDEO", "--file")
        from gesturefsm.hand.video import VideoSource

        return VideoSource(args.file, camera_config(args), args.mp_model, args.camera_width or None,
                           realtime=args.realtime)
    if name == "webcam":
        from gesturefsm.hand.video import WebcamSource

        return WebcamSource(index or 0, camera_config(args), args.mp_model, args.camera_width or 640,
                            reconnect=reconnect)
    if args.file or name == "replay":
        if not args.file:
            raise ConfigError("--source replay needs --file RECORDING", "--file")
        from gesturefsm.hand.recording import ReplaySource

        return ReplaySource(args.file, realtime=args.realtime)
    if name == "leap":
        from gesturefsm.hand.leap_live import LeapLiveSource

        return LeapLiveSource()
    return _synthetic(args)


def _filter_factory(args, src=None):
    """The position filter asked for; else the source's own default (camera sources filter)."""
    from gesturefsm.hand.filters import OneEuroConfig

    if args.filter == "none":
        return None
    if args.filter:
        return OneEuroConfig.parse(args.filter).factory()
    default = getattr(src, "default_filter", None)
    return default.factory() if default is not None else None


# -- commands -----------------------------------------------------------------

def cmd_replay(args) -> int:
    """Run the hand stage over a source and report what came through."""
    from gesturefsm.hand.pipeline import HandPipeline

    src = open_source(args)
    pipe = HandPipeline(filter_factory=_filter_factory(args, src))
    sides = {"left": 0, "right": 0}
    labels: dict[str, int] = {}
    t_first = t_last = None
    wall0 = time.perf_counter()
    with src:
        for step in pipe.run(src):
            for side in step.processed:
                sides[side] += 1
            if step.frame.label:
                labels[step.frame.label] = labels.get(step.frame.label, 0) + 1
            if not step.frame.independent:
                t_first = step.frame.timestamp if t_first is None else t_first
                t_last = step.frame.timestamp
    wall = time.perf_counter() - wall0
    stats = pipe.stats()
    sim_s = (t_last - t_first) if t_first is not None else 0.0
    out = {"source": type(src).__name__, **stats, "hand_frames": sides, "labels": labels,
           "sim_s": round(sim_s, 3), "wall_s": round(wall, 3),
           "frames_per_s": round(stats["frames_in"] / wall, 1) if wall > 0 else None}
    skipped = ", ".join(f"{k} {v}" for k, v in stats["skipped"].items()) or "none"
    human = (f"{out['source']}: {stats['frames_in']} frames ({sim_s:.1f} s) in {wall:.2f} s wall, "
             f"{out['frames_per_s']} frames/s\n"
             f"  hands: right {sides['right']}, left {sides['left']}; skipped: {skipped}; "
             f"hand id changes {stats['hand_changes']}, low-confidence hands {stats['low_confidence_hands']}")
    if labels:
        human += "\n  labels: " + ", ".join(f"{k} {v}" for k, v in sorted(labels.items()))
    _emit(args, human, out)
    return EXIT_OK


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
    out = Path(args.out) / args.user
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
        save_recording(path, src, overwrite=args.overwrite, user=args.user, label=label, rep=rep,
                       rate_hz=src.rate_hz, source="synthetic", seed=seed)
        written.append(str(path))
    _emit(args, f"wrote {len(written)} recordings to {out}", {"written": len(written), "dir": str(out)})
    return EXIT_OK


def cmd_recognize(args) -> int:
    """One JSON line per source frame: what the recognizer selects, what is on, the events."""
    from gesturefsm.hand.pipeline import HandPipeline
    from gesturefsm.recognize.factory import recognizer_for_model_dir
    from gesturefsm.recognize.rules.gestureset import load_gestures
    from gesturefsm.recognize.trace import TraceSummary, trace

    gs = load_gestures(args.gestures)
    recognizer = recognizer_for_model_dir(gs, args.model)
    src = open_source(args)
    pipe = HandPipeline(filter_factory=_filter_factory(args, src))
    summary = TraceSummary()
    to_file = args.jsonl not in (None, "-")
    out = open(args.jsonl, "w") if to_file else sys.stdout
    try:
        with src:
            for tr in trace(src, recognizer, pipe, args.side):
                summary.add(tr)
                out.write(json.dumps(tr.as_dict()) + "\n")
    finally:
        if to_file:
            out.close()
    print(f"{type(src).__name__}: {summary.text()}", file=sys.stderr)
    if args.json:
        print(json.dumps({"source": type(src).__name__, **summary.as_dict(), **pipe.stats()}))
    return EXIT_OK


def _record_source(args) -> int:
    """One recording of what a source delivers (a video file whole, a live source for --seconds)
    as ``OUT/<user>/<label>-<rep>.npz``, at the next free repetition (nothing is overwritten)."""
    from dataclasses import asdict

    from gesturefsm.hand.recording import EXT, save_recording
    from gesturefsm.ui.live import next_rep

    if not args.label:
        raise ConfigError("recording a source needs --label NAME (e.g. wave or swipe#palm)", "--label")
    src = open_source(args)
    name = type(src).__name__
    frames = []
    with src:
        live = getattr(src, "live", False)   # a device runs until --seconds; files end by themselves
        for f in src:
            frames.append(f)
            if live and f.timestamp - frames[0].timestamp >= args.seconds:
                break
    folder = Path(args.out) / args.user
    rep = next_rep(Path(args.out), args.user, args.label)
    meta = {"user": args.user, "label": args.label, "rep": rep, "rate_hz": getattr(src, "rate_hz", 100.0),
            "source": name}
    if hasattr(src, "camera"):
        cam = asdict(src.camera)
        cam["box_center"] = [float(v) for v in cam["box_center"]]
        meta["camera"] = cam
    if getattr(src, "path", None) is not None:
        meta["file"] = str(src.path)
    path = save_recording(folder / f"{args.label}-{rep}{EXT}", frames, **meta)
    hands = sum(bool(f.hands) for f in frames)
    _emit(args, f"recorded {len(frames)} frames ({hands} with a hand) from {name} -> {path}",
          {"written": 1, "path": str(path), "frames": len(frames), "hand_frames": hands})
    return EXIT_OK


def _recover(args) -> int:
    """``record --recover DIR``: every half-written recording made whole from its complete chunks."""
    from gesturefsm.hand.recording import recover

    done = recover(args.recover, overwrite=args.overwrite)
    lines = [f"{d['part']}: {d['error']}" if "error" in d else
             f"{d['path']}: recovered {d['frames']} frames ({d['chunks']} chunks; {d['lost_bytes']} bytes cut short)"
             for d in done]
    _emit(args, "\n".join(lines) or f"no half-written recordings under {args.recover}", {"recovered": done})
    return EXIT_OK if all("error" not in d for d in done) else EXIT_FAILED


def cmd_features(args) -> int:
    """List feature names, or write a recording's processed frames as CSV."""
    from gesturefsm.hand.features import FEATURE_NAMES
    from gesturefsm.hand.featuresets import AUTHOR_V1_NAMES, author_v1
    from gesturefsm.hand.pipeline import HandPipeline

    if args.names or not (args.file or args.source != "synthetic" or args.script):
        names = AUTHOR_V1_NAMES if args.set == "author_v1" else FEATURE_NAMES
        _emit(args, "\n".join(names), {"features": list(names)})
        return EXIT_OK
    src = open_source(args)
    pipe = HandPipeline(filter_factory=_filter_factory(args, src))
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
    dest = open(args.csv, "w") if args.csv else sys.stdout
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


def cmd_check(args) -> int:
    """Validate files and folders (every YAML file under a folder; model folders by their card);
    every problem is printed as ``file:line: message``, then exit 2 if there was any."""
    from gesturefsm.checks import check_paths

    results = check_paths(args.paths)
    bad = [r for r in results if r.error]
    for r in bad:
        print(r.error, file=sys.stderr)
    human = "\n".join(f"{r.path}: ok ({r.kind})" for r in results if not r.error)
    _emit(args, human, {"ok": not bad, "files": {r.path: r.kind for r in results if not r.error},
                        "problems": [r.error for r in bad]})
    return EXIT_BAD_INPUT if bad else EXIT_OK


def _data_files(args, users: str | None = None, exclude: str | None = None):
    """The dataset files the flags select, each read with progress on stderr (many files take minutes)."""
    from gesturefsm.hand.dataset import scan, select_users
    from gesturefsm.progress import track

    files = select_users(scan(args.data, args.classes), users, exclude)
    return track(files, f"reading {args.data}", unit="files")


def _load_eval_data(args, gs):
    from gesturefsm.hand.dataset import load_label_map
    from gesturefsm.recognize.evaluate import prepare

    files = _data_files(args, args.users, args.exclude_users)
    return prepare(files, load_label_map(args.labels), set(gs.names))


def _print_report(args, report, title: str, tail: str = "") -> None:
    if args.plot:
        report.plot(args.plot, title)
    extra = report.extra
    human = f"{title}\n{report.text()}"
    if extra.get("accuracy_judged") is not None:
        human += (f"\nabstained (unknown) {extra['abstention_rate']:.1%}; "
                  f"accuracy on judged frames {extra['accuracy_judged']:.1%}")
    _emit(args, human + (f"\n{tail}" if tail else ""), report.as_dict())


def cmd_train(args) -> int:
    """Train a learned static recognizer and save it (safetensors + card)."""
    from gesturefsm.hand.dataset import load_label_map
    from gesturefsm.progress import epochs
    from gesturefsm.recognize.static import model as staticmodel
    from gesturefsm.recognize.static.data import load_static

    if args.what == "dynamic":
        return _train_dynamic(args)
    files = _data_files(args, args.users, args.exclude_users)
    data = load_static(files, load_label_map(args.labels), args.timeseries, feature_set=args.features)
    summary = {"data": str(args.data), "users": sorted(set(data.users)), "timeseries": args.timeseries,
               "seed": args.seed}
    model = staticmodel.train(data.x, data.labels, args.model, seed=args.seed, epochs=args.epochs,
                              progress=epochs(), summary=summary, feature_set=args.features,
                              calibrate_users=data.users if args.calibrate else None)
    model.abstain = staticmodel.Abstain.parse(args.abstain)
    staticmodel.save(model, args.out)
    out = {"out": args.out, "model": args.model, "classes": model.classes, "samples": len(data.labels),
           "temperature": float(model.clf.temperature),
           "trained_s": model.card["trained_s"]}
    _emit(args, f"trained {args.model} on {len(data.labels)} samples of {len(model.classes)} classes from "
                f"{len(summary['users'])} users in {model.card['trained_s']:.1f} s; wrote {args.out}", out)
    return EXIT_OK


def _dynamic_options(args, **over):
    from gesturefsm.recognize.dynamic.model import Options

    kw = {"method": args.method, "distance": args.distance, "k": args.k, "band": args.band, "seed": args.seed}
    if args.min_prob is not None:
        kw["min_prob"] = args.min_prob
    return Options(**{**kw, **over})


def _load_dynamic_data(args):
    from gesturefsm.hand.dataset import load_label_map
    from gesturefsm.recognize.dynamic.data import load_dynamic

    files = _data_files(args, args.users, args.exclude_users)
    return load_dynamic(files, load_label_map(args.labels), None, args.cut)   # the side seen most


def _train_dynamic(args) -> int:
    """Train a dynamic-gesture model (templates / ProMPs) and save it."""
    from gesturefsm.recognize.dynamic import model as dynamicmodel

    if args.model != "gp":
        raise ConfigError("--model is for static models; choose a dynamic one with --method", "--model")
    data = _load_dynamic_data(args)
    summary = {"data": str(args.data), "cut": args.cut, "skipped": data.skipped}
    if args.method == "net":
        return _train_net(args, data, summary)
    model = dynamicmodel.train(data.tracks, data.labels, data.users, opts=_dynamic_options(args), summary=summary)
    dynamicmodel.save(model, args.out)
    cal = model.card["calibration"]
    out = {"out": args.out, "method": model.opts.method, "distance": model.opts.distance, "classes": model.classes,
           "samples": len(data.labels), "trained_s": model.card["trained_s"], **cal}
    held = f"; held-out users {cal['heldout_accuracy']:.1%}" if "heldout_accuracy" in cal else ""
    _emit(args, f"trained {model.opts.method} ({model.opts.distance}) on {len(data.labels)} recordings of "
                f"{len(model.classes)} gestures from {len(set(data.users))} users in {model.card['trained_s']:.1f} s"
                f"{held}; wrote {args.out}", out)
    return EXIT_OK


def _train_net(args, data, summary) -> int:
    """Train the landmark network (recognize/dynamic/net.py) and save it."""
    from gesturefsm.progress import epochs
    from gesturefsm.recognize.dynamic import net as dynamicnet

    kw = {"seed": args.seed, **({"epochs": args.epochs} if args.epochs else {}),
          **({"min_prob": args.min_prob} if args.min_prob is not None else {})}
    model = dynamicnet.train(data.tracks, data.labels, data.users, dynamicnet.NetOptions(**kw),
                             {**summary, "classes_flag": args.classes}, progress=epochs())
    dynamicnet.save(model, args.out)
    cal = model.card["calibration"]
    out = {"out": args.out, "method": "net", "classes": model.classes, "samples": len(data.labels),
           "parameters": model.card["parameters"], "trained_s": model.card["trained_s"], **cal}
    held = f"; held-out users {cal['heldout_accuracy']:.1%}" if "heldout_accuracy" in cal else ""
    _emit(args, f"trained net ({model.card['parameters']} parameters) on {len(data.labels)} recordings of "
                f"{len(model.classes)} gestures from {len(set(data.users))} users in {model.card['trained_s']:.1f} s"
                f"{held}; wrote {args.out}", out)
    return EXIT_OK


def _eval_dynamic(args, model) -> int:
    from gesturefsm.recognize.evaluate import evaluate_dynamic

    data = _load_dynamic_data(args)
    report = evaluate_dynamic(model, data, args.split)
    e = report.extra
    kind = "net" if e["method"] == "net" else f"{e['method']} ({e['distance']})"
    _print_report(args, report, f"{kind} model {args.model} on {args.data}: {report.total} recordings",
                  f"top class (no abstention) {e['accuracy_top']:.1%}"
                  + (f", ECE {e['ece']:.3f}" if e["ece"] is not None else "") + f", {e['ms_per_query']:.2f} ms per query")
    return EXIT_OK


def _eval_learned(args) -> int:
    from gesturefsm.hand.dataset import load_label_map
    from gesturefsm.recognize.dynamic import model as dynamicmodel
    from gesturefsm.recognize.evaluate import evaluate_static
    from gesturefsm.recognize.static import model as staticmodel
    from gesturefsm.recognize.static.data import load_static

    if dynamicmodel.is_dynamic(args.model):
        return _eval_dynamic(args, dynamicmodel.load(args.model))
    model = staticmodel.load(args.model)
    files = _data_files(args, args.users, args.exclude_users)
    data = load_static(files, load_label_map(args.labels), args.timeseries, feature_set=model.feature_set)
    report = evaluate_static(model, data, args.split)
    e = report.extra
    _print_report(args, report, f"{model.kind} model {args.model} on {args.data}: {report.total} samples",
                  f"ECE {e['ece']:.3f}, {e['ms_per_frame']:.2f} ms per frame" if e["ece"] is not None else "")
    return EXIT_OK


def cmd_eval(args) -> int:
    """Score a recognizer on a dataset (frame by frame, as live)."""
    from gesturefsm.recognize.evaluate import evaluate_deterministic
    from gesturefsm.recognize.rules.gestureset import load_gestures

    if args.model:
        return _eval_learned(args)
    if args.recognizer != "deterministic":
        raise ConfigError(f"recognizer {args.recognizer!r} needs --model MODEL_DIR", "--recognizer")
    gs = load_gestures(args.gestures)
    data = _load_eval_data(args, gs)
    report = evaluate_deterministic(gs, data, args.side)
    _print_report(args, report, f"deterministic recognizer ({gs.path}) on {args.data}: {len(data)} recordings")
    return EXIT_OK


def cmd_tune(args) -> int:
    """Grid-search a gesture file's thresholds on (some users of) a dataset; write a tuned copy."""
    import yaml

    from gesturefsm.recognize.evaluate import evaluate_deterministic
    from gesturefsm.progress import reporter
    from gesturefsm.recognize.rules.gestureset import load_gestures, parse_gestures
    from gesturefsm.recognize.rules.tune import tune

    gs = load_gestures(args.gestures)
    data = _load_eval_data(args, gs)
    result = tune(gs, data, passes=args.passes, side=args.side, workers=args.workers,
                  progress=reporter("tuning", "thresholds"))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    header = (f"# tuned by `gesturefsm tune` from {gs.path} on {args.data}"
              f"{' users ' + args.users if args.users else ''}"
              f"{' without ' + args.exclude_users if args.exclude_users else ''}\n")
    Path(args.out).write_text(header + yaml.safe_dump(result.raw, sort_keys=False))
    parse_gestures(result.raw, args.out)
    out = {"before": result.before, "after": result.after, "changes": result.changes, "out": args.out}
    human = (f"accuracy on the tuning data: {result.before:.1%} -> {result.after:.1%}; wrote {args.out}\n"
             + "\n".join(f"  {k}: {a} -> {b}" for k, (a, b) in result.changes.items()))
    if args.test_users:
        from gesturefsm.hand.dataset import load_label_map
        from gesturefsm.recognize.evaluate import prepare

        test = prepare(_data_files(args, args.test_users), load_label_map(args.labels), set(gs.names))
        untuned = evaluate_deterministic(gs, test, args.side).accuracy
        tuned = evaluate_deterministic(load_gestures(args.out), test, args.side).accuracy
        out.update({"test_untuned": untuned, "test_tuned": tuned})
        human += f"\non the test users: untuned {untuned:.1%}, tuned {tuned:.1%}"
    _emit(args, human, out)
    return EXIT_OK


def cmd_ik(args) -> int:
    """Solve one IK goal for the iiwa's tool in its base frame."""
    from gesturefsm.robot.ik import IKSolver

    try:
        res = IKSolver().solve(args.pos, args.quat, seed_q=args.q0)
    except ValueError as e:
        raise ConfigError(str(e), "--pos") from None
    d = res.as_dict()
    human = (f"{'converged' if res.converged else 'NOT converged'}: q = {', '.join(f'{v:.4f}' for v in res.q)}\n"
             f"  position error {res.pos_err_m * 1e3:.3f} mm, orientation error {res.rot_err_rad:.2e} rad, "
             f"manipulability {res.manipulability:.4f}, {res.ms:.2f} ms")
    _emit(args, human, d)
    return EXIT_OK if res.converged else EXIT_FAILED


def cmd_bench(args) -> int:
    from gesturefsm.robot import ikbench

    if args.what != "ik":
        raise ConfigError(f"unknown bench {args.what!r} (known: ik)", "bench")
    out = ikbench.bench_ik(args.goals)
    plane = ikbench.plane_test()
    if args.plot:
        ikbench.plane_plot(plane, args.plot)
    err = [e for row in plane["pos_err_m"] for e in row]
    out["plane"] = {"cells": len(err), "under_1mm": sum(e < 1e-3 for e in err), "under_1cm": sum(e < 1e-2 for e in err)}
    lines = [f"{k:8s} success {v['success_rate']:.1%}  p50 {v['p50_ms']:.2f} ms  p99 {v['p99_ms']:.2f} ms  "
             f"max pos err {v['max_pos_err_m'] or float('nan'):.2e} m  max rot err {v['max_rot_err_rad'] or float('nan'):.2e} rad"
             for k, v in out.items() if isinstance(v, dict) and "p50_ms" in v]
    _emit(args, "\n".join(lines) + "\n" + ikbench.plane_text(plane), out)
    return EXIT_OK


def cmd_run(args) -> int:
    """Run a scenario headless; exit 0 when every criterion holds, 1 otherwise."""
    from gesturefsm.scenario.runner import run
    from gesturefsm.scenario.spec import load_scenario

    if args.gui and sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or
                                                                os.environ.get("WAYLAND_DISPLAY")):
        raise ConfigError("needs a display (DISPLAY is not set): run without --gui, headless", "--gui")
    from gesturefsm import shipped

    sc = load_scenario(shipped.scenario(args.scenario))
    robot = None
    if args.robot:
        from gesturefsm.robot.interface import robot_from_cli

        robot = robot_from_cli(args.robot)
    tty = sys.stderr.isatty() and not args.json

    def progress(t):
        if tty:
            print(f"\r  {t:6.1f} s simulated", end="", file=sys.stderr, flush=True)

    recorder = None
    if args.video or args.snapshot:
        from gesturefsm.robot.render import Recorder, SceneCamera, check_output

        for flag in ("video", "snapshot"):
            if getattr(args, flag):
                check_output(getattr(args, flag), f"--{flag}")
        w, _, h = (args.view_size or "480x360").partition("x")
        try:
            camera = SceneCamera(width=int(w), height=int(h))
        except ValueError:
            raise ConfigError(f"--view-size is WIDTHxHEIGHT, got {args.view_size!r}", "--view-size") from None

        def observe(engine):
            nonlocal recorder
            recorder = Recorder(engine.sim, camera, fps=args.video_fps, keep_all=bool(args.video))
            return recorder
    else:
        observe = None
    r = run(sc, seed=args.seed, realtime=args.realtime, gui=args.gui, log_path=args.log, progress=progress,
            robot=robot, observe=observe)
    if tty:
        print(file=sys.stderr)
    if recorder is not None:
        from gesturefsm.robot.render import write_png

        if args.video:
            recorder.write_video(args.video)
            print(f"wrote {args.video} ({len(recorder.frames)} frames)", file=sys.stderr)
        if args.snapshot and recorder.last is not None:
            write_png(recorder.last, args.snapshot)
            print(f"wrote {args.snapshot}", file=sys.stderr)
    lines = [f"{'PASS' if r.success else 'FAIL'} {sc.path}: {r.sim_s:.1f} s simulated in {r.wall_s:.2f} s "
             f"({r.sim_s / max(r.wall_s, 1e-9):.0f}x real time), stopped: {r.stopped}"]
    for o in r.criteria + r.failed_by:
        lines.append(f"  [{'ok' if o.ok else 'FAILED' if o.checked else 'NOT CHECKED'}] {o.criterion}: {o.why}")
    lines.append(f"  gestures detected: {', '.join(f'{k} {v}' for k, v in sorted(r.gestures.items())) or 'none'}")
    lines.append(f"  safety events: {', '.join(f'{e} at {t:.1f} s' for t, e in r.safety_events) or 'none'}")
    if r.task_s is not None:
        lines.append(f"  task time: {r.task_s:.1f} s")
    _emit(args, "\n".join(lines), r.as_dict())
    return EXIT_OK if r.success else EXIT_FAILED


def cmd_study(args) -> int:
    """Many seeded operators of varied skill: the thesis's user-study tables (7.3-7.5)."""
    from gesturefsm.progress import reporter
    from gesturefsm.scenario.study import run_study, study_text
    from gesturefsm.scenario.spec import load_scenario

    from gesturefsm import shipped

    path = str(shipped.scenario(args.scenario))
    load_scenario(path)  # bad files fail here, before any worker starts
    out = run_study(path, args.operators, workers=args.workers, ray_address=args.ray,
                    skills=args.skills.split(","), seed0=args.seed, hands=args.hands,
                    hands_labels=args.hands_labels, model=args.model,
                    hands_users=args.hands_users.split(",") if args.hands_users else None,
                    progress=reporter("study", "runs"))
    _emit(args, study_text(out), out)
    return EXIT_OK


def cmd_diagram(args) -> int:
    """Draw a behaviour's state machine: .md (mermaid text), .svg/.png (graphviz when installed)."""
    from gesturefsm.machine.diagram import draw

    kind, written = draw(args.behaviour, args.out, scene=args.scene)
    _emit(args, f"wrote {written} ({kind})", {"out": written, "format": kind})
    return EXIT_OK


def cmd_dashboard(args) -> int:
    """The terminal dashboard: the shipped demo (synthetic hand), a scenario, a recording, or a live Leap.
    A bad file or a missing device is shown in the app."""
    from gesturefsm.ui.dashboard import Dashboard, build

    name, index = _source_name(args)
    source = args.source
    if args.file and name == "synthetic":
        source = _file_source(args.file)
    camera = None
    if source.partition(":")[0] in ("video", "webcam"):
        camera = {"camera": camera_config(args), "model": args.mp_model, "width": args.camera_width or None}
    robot = None
    if args.robot:
        from gesturefsm.robot.interface import robot_from_cli

        robot = robot_from_cli(args.robot)
    from gesturefsm import shipped

    scenario = str(shipped.scenario(args.scenario)) if args.scenario else None
    loop, what, problem = build(source, args.file, scenario, args.scene, args.behaviour, camera=camera,
                                robot=robot)
    Dashboard(loop, what, problem=problem).run()
    if problem:   # said in the app; the shell hears it too
        print(f"dashboard: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return EXIT_OK


def cmd_examples(args) -> int:
    """List the shipped scenarios: ``gesturefsm run NAME`` runs one."""
    from gesturefsm import shipped

    found = shipped.examples()
    width = max(len(e.name) for e in found)
    human = "\n".join(f"{e.name:{width}s}  {e.description}" for e in found)
    human += f"\n(in {shipped.folder() / 'examples'}; run one: gesturefsm run NAME)"
    _emit(args, human, {"examples": [{"name": e.name, "path": str(e.path), "description": e.description}
                                     for e in found]})
    return EXIT_OK


def cmd_sim_robot(args) -> int:
    """Our simulated iiwa as a ROS 2 robot over Zenoh, until Ctrl-C (or --seconds)."""
    from gesturefsm import shipped
    from gesturefsm.robot.ros2.config import load_config
    from gesturefsm.robot.ros2.link import require
    from gesturefsm.robot.ros2.simrobot import serve
    from gesturefsm.robot.scene import load_scene

    require()
    scene = load_scene(args.scene or shipped.path("scenes/all_tasks.yaml"))
    cfg = load_config(args.config, args.endpoint)
    stats = serve(scene, cfg, gui=args.gui, seconds=args.seconds,
                  say=lambda m: print(m, file=sys.stderr, flush=True))
    _emit(args, "", stats)
    print(f"sim-robot: {stats['steps']} steps; refused {sum(stats['rejected'].values())} sample(s)"
          + "".join(f"; {k}: {v}" for k, v in stats["last_error"].items()), file=sys.stderr)
    return EXIT_OK


def cmd_robot_echo(args) -> int:
    """Print what arrives from and is sent to a ROS 2 arm on the configured topics."""
    from gesturefsm.robot.ros2.config import load_config
    from gesturefsm.robot.ros2.echo import watch
    from gesturefsm.robot.ros2.link import require
    from gesturefsm.robot.scene import load_scene

    require()
    scene = load_scene(args.scene) if args.scene else None
    stats = watch(load_config(args.config, args.endpoint), scene, args.seconds, say=lambda m: print(m, file=sys.stderr, flush=True))
    _emit(args, "", stats)
    return EXIT_OK


def _add_data_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data", required=True, help="dataset folder DIR/<user>/<label>[#variant]-<rep>.<ext>")
    p.add_argument("--labels", help="YAML map of dataset labels to gesture names or none")
    p.add_argument("--classes", type=int, choices=[14, 28], default=14,
                   help="SHREC'17 / DHG folders: the 14 gestures or the 28 (gesture x one finger / whole hand)")
    p.add_argument("--gestures", help="gesture file (default: the shipped gestures/thesis.yaml)")
    p.add_argument("--users", help="only these users (comma-separated)")
    p.add_argument("--exclude-users", help="leave these users out (comma-separated)")
    p.add_argument("--side", choices=["left", "right"], default="right")
    p.add_argument("--json", action="store_true")


def _add_dynamic_args(p: argparse.ArgumentParser) -> None:
    from gesturefsm.recognize.dynamic.model import DISTANCES, METHODS

    p.add_argument("--method", choices=(*METHODS, "net"), default="knn", help="dynamic: knn (each with each), "
                   "sample, promp-mean (thesis methods 1-3), promp (likelihood) or net (a network on hand21 landmarks)")
    p.add_argument("--distance", choices=tuple(DISTANCES), default="dtw", help="dynamic template methods' distance")
    p.add_argument("--k", type=int, default=1, help="dynamic knn: neighbours per class")
    p.add_argument("--band", type=float, default=0.1, help="DTW band half-width as a fraction of the length")
    p.add_argument("--min-prob", type=float, help="dynamic: unknown under this top probability")
    p.add_argument("--cut", default="auto", help="dynamic: gesture window auto, all or labels")


def _command(sub, name: str, help: str, description: str, examples: list[str]) -> argparse.ArgumentParser:
    """A subcommand whose ``--help`` says what it does and shows how it is used."""
    import textwrap

    return sub.add_parser(name, help=help, description=textwrap.fill(description, 88),
                          epilog="examples:\n" + "\n".join(f"  {e}" for e in examples),
                          formatter_class=argparse.RawDescriptionHelpFormatter)


def build_parser() -> argparse.ArgumentParser:
    from importlib.metadata import PackageNotFoundError, version

    try:
        ver = version("gesturefsm")
    except PackageNotFoundError:
        ver = "unknown (not installed)"
    p = _Parser(prog="gesturefsm", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"gesturefsm {ver}")
    sub = p.add_subparsers(dest="command", required=True, metavar="command", parser_class=_Parser)

    r = _command(sub, "replay", "run the hand stage over a source and summarise it",
                 "Run the hand stage (filters, features) over a source and summarise it: frames, hands, dropped "
                 "frames and why, the gestures the synthetic hand performed.",
                 ["gesturefsm replay --source synthetic --seed 3 --json",
                  "gesturefsm replay ../shared/data/guinevere/01/tap-1.json",
                  "gesturefsm replay run.npz --realtime --filter one-euro:min_cutoff=1,beta=5"])
    _add_source_args(r)
    r.add_argument("recording", nargs="?", help="shorthand for --file RECORDING")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=cmd_replay)

    rec = _command(sub, "record", "record synthetic performances, a video or a live source into a dataset folder",
                 "Record into a dataset folder DIR/<user>/<label>-<rep>.npz: every shipped gesture performed by "
                 "the synthetic hand, a --script, a video, or a live source for --seconds. Recordings are written "
                 "in flushed chunks; --recover makes half-written ones whole.",
                 ["gesturefsm record --source synthetic --out data/ --user me --reps 3",
                  "gesturefsm record --script my_script.yaml --label wave --out data/",
                  "gesturefsm record --recover data/"])
    _add_source_args(rec)
    rec.add_argument("--out", help="dataset folder (DIR/<user>/<label>-<rep>.npz); required unless --recover")
    rec.add_argument("--user", default="synthetic_00")
    rec.add_argument("--label", help="label of a --script recording (default: the script's name)")
    rec.add_argument("--reps", type=count(1), default=3, help="repetitions of each gesture")
    rec.add_argument("--seconds", type=float, default=5.0, help="how long to record a live source (webcam, leap)")
    rec.add_argument("--overwrite", action="store_true", help="replace recordings that already exist")
    rec.add_argument("--recover", metavar="DIR",
                     help="make every half-written recording (*.npz.part) under DIR whole from its complete chunks")
    rec.add_argument("--json", action="store_true")
    rec.set_defaults(func=cmd_record)

    rz = _command(sub, "recognize", "one JSON line per source frame: the selected gesture, what is on, events",
                  "Run any source through the hand stage and a recognizer and write one JSON line per frame: "
                  "{frame, t, hand, selected, on, events}. The summary goes to stderr (--json: also a JSON "
                  "object as the last stdout line).",
                  ["gesturefsm recognize --source video --file ../shared/data/video/hand.mp4",
                   "gesturefsm recognize ../shared/data/guinevere/01/tap-1.json --jsonl tap.jsonl --json",
                   "gesturefsm recognize --source webcam --model gp/"])
    _add_source_args(rz)
    rz.add_argument("recording", nargs="?", help="shorthand for --file RECORDING")
    rz.add_argument("--gestures", help="gesture file (default: the shipped gestures/thesis.yaml)")
    rz.add_argument("--model", help="a trained static or dynamic model folder in place of the rules")
    rz.add_argument("--side", choices=["left", "right"], default="right", help="whose selection to report")
    rz.add_argument("--jsonl", metavar="OUT", help="write the per-frame lines here instead of stdout")
    rz.add_argument("--json", action="store_true")
    rz.set_defaults(func=cmd_recognize)

    f = _command(sub, "features", "list feature names or dump processed frames as CSV",
                 "List the feature names a gesture file can use, or write the processed frames of a source as CSV "
                 "(one row per frame and hand).",
                 ["gesturefsm features --names",
                  "gesturefsm features ../shared/data/mmhgr/user_01/five.json --set author_v1 --csv five.csv"])
    _add_source_args(f)
    f.add_argument("recording", nargs="?", help="shorthand for --file RECORDING")
    f.add_argument("--names", action="store_true", help="only list the feature names")
    f.add_argument("--set", choices=["full", "author_v1"], default="full")
    f.add_argument("--side", choices=["left", "right"], default="right")
    f.add_argument("--csv", help="write CSV here instead of stdout")
    f.add_argument("--json", action="store_true")
    f.set_defaults(func=cmd_features)

    c = _command(sub, "check", "validate gesture, scene, behaviour, scenario and mapping files, model folders",
                 "Check any mix of files and folders: every YAML file under a folder, model folders by their "
                 "card.json. Every problem is printed (file:line: message), then the exit code is 2 if there "
                 "was any.",
                 ["gesturefsm check behaviours/ scenes/ gestures/ examples/",
                  "gesturefsm check my_behaviour.yaml gp/ dyn/ --json"])
    c.add_argument("paths", nargs="+", help="files and folders to check")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_check)

    e = _command(sub, "eval", "score a recognizer on a dataset: confusion matrix, accuracy",
                 "Score a recognizer on a dataset: accuracy, per-class recall, the confusion matrix, how often it "
                 "says unknown. The gesture rules by default, or a trained --model; --split users retrains without"
                 " each user in turn.",
                 ["gesturefsm eval --data ../shared/data/mmhgr --labels examples/labels/mmhgr.yaml --json",
                  "gesturefsm eval --model gp/ --data ../shared/data/mmhgr --users user_01,user_02 --plot cm.png",
                  "gesturefsm eval --model dyn/ --data ../shared/data/guinevere --split users"])
    e.add_argument("--recognizer", default="deterministic", choices=["deterministic", "learned"])
    e.add_argument("--model", help="a trained model folder (gesturefsm train static)")
    e.add_argument("--split", choices=["users"], help="leave-one-user-out: retrain without each user in turn")
    e.add_argument("--timeseries", default="every:10", help="middle, mean or every:K (for recordings)")
    _add_data_args(e)
    e.add_argument("--plot", help="save the confusion matrix as a PNG")
    e.add_argument("--cut", default="auto", help="dynamic models: gesture window auto, all or labels")
    e.set_defaults(func=cmd_eval)

    tr = _command(sub, "train", "train a learned recognizer (static: gp or bnn; dynamic: templates, ProMP)",
                 "Train a learned recognizer and write it as a model folder (weights.safetensors + card.json): "
                 "static poses with a GP or a Bayesian network, dynamic gestures with DTW templates, ProMPs or the"
                 " landmark network.",
                 ["gesturefsm train static --model gp --data ../shared/data/mmhgr --exclude-users user_01 --out gp/",
                  "gesturefsm train dynamic --data ../shared/data/guinevere --exclude-users 03 --out dyn/",
                  "gesturefsm train dynamic --method net --data ../shared/data/shrec17 --epochs 5 --out net/"])
    tr.add_argument("what", choices=["static", "dynamic"], help="static poses or dynamic (moving) gestures")
    tr.add_argument("--model", choices=["gp", "bnn"], default="gp", help="static model kind")
    tr.add_argument("--calibrate", action="store_true",
                    help="static: fit the softmax temperature on held-out training users (training x2)")
    tr.add_argument("--features", choices=["pose_v1", "pose_v2", "pose_hand"], default="pose_v1",
                    help="static: pose feature set (v2 adds bone directions: more accurate, rejects worse; "
                         "pose_hand: nothing that depends on the palm's orientation)")
    _add_dynamic_args(tr)
    tr.add_argument("--out", required=True, help="model folder to write (weights.safetensors + card.json)")
    tr.add_argument("--timeseries", default="every:10", help="middle, mean or every:K (for recordings)")
    tr.add_argument("--epochs", type=count(1), help="training epochs (default: the model's)")
    tr.add_argument("--seed", type=count(0), default=0, help="random seed of the training")
    tr.add_argument("--abstain", help="unknown when e.g. max_prob=0.6,epistemic=0.3 (default max_prob=0.6)")
    _add_data_args(tr)
    tr.set_defaults(func=cmd_train)

    t = _command(sub, "tune", "grid-search gesture thresholds on a dataset, write a tuned copy",
                 "Search the thresholds of a gesture file for the best frame accuracy on a dataset (coordinate "
                 "search over the values), and write the tuned copy; --test-users scores both on users left out.",
                 ["gesturefsm tune --data ../shared/data/mmhgr --labels examples/labels/mmhgr.yaml "
                  "--exclude-users user_01 --test-users user_01 --out tuned.yaml"])
    _add_data_args(t)
    t.add_argument("--out", required=True, help="where to write the tuned gesture file")
    t.add_argument("--test-users", help="also score untuned vs tuned on these users")
    t.add_argument("--passes", type=count(1), default=2, help="coordinate-search passes over the thresholds")
    t.add_argument("--workers", type=count(1), default=1, help="score candidates in this many processes")
    t.set_defaults(func=cmd_tune)

    k = _command(sub, "ik", "solve IK for a tool pose in the iiwa's base frame",
                 "Solve inverse kinematics for a tool position (and orientation) in the iiwa's base frame, metres "
                 "and an xyzw quaternion; prints the joint angles and the pose error.",
                 ["gesturefsm ik --pos 0.5 0 0.1 --quat 1 0 0 0 --json",
                  "gesturefsm ik --pos 0.4 0.2 0.3 --q0 0 0.5 0 -1.2 0 1 0"])
    k.add_argument("--pos", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"))
    k.add_argument("--quat", type=float, nargs=4, metavar=("X", "Y", "Z", "W"), help="orientation (xyzw); free if absent")
    k.add_argument("--q0", type=float, nargs=7, metavar="Q", help="warm-start joint angles (rad), 7 of them")
    k.add_argument("--json", action="store_true")
    k.set_defaults(func=cmd_ik)

    b = _command(sub, "bench", "measurements (ik)",
                 "Measure the IK solver: success rate, time per solve (p50, p99) and errors over random reachable "
                 "goals, and a plane of goals across the table.",
                 ["gesturefsm bench ik --goals 100 --json",
                  "gesturefsm bench ik --plot plane.png"])
    b.add_argument("what", choices=["ik"], help="what to measure")
    b.add_argument("--goals", type=count(1), default=300, help="random reachable goals to solve")
    b.add_argument("--plot", help="save the plane test as a PNG")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_bench)

    r = _command(sub, "run", "run a scenario headless (the main job)",
                 "Run a scenario headless: its scene, behaviour and recognizer with a simulated operator, until "
                 "its script ends or time runs out; print each success criterion. Exit 0 when all hold, 1 when one"
                 " fails. SCENARIO is a file or a shipped example's name (gesturefsm examples).",
                 ["gesturefsm run pick_place",
                  "gesturefsm run examples/drawer.yaml --log run.jsonl --json",
                  "gesturefsm run pick_place --video run.gif --snapshot end.png"])
    r.add_argument("scenario", help="a scenario file, or a shipped example's name (pick_place)")
    r.add_argument("--seed", type=count(0), help="operator seed (default: the scenario's)")
    r.add_argument("--realtime", action="store_true", help="pace the run at real time")
    r.add_argument("--gui", action="store_true", help="show pybullet's window (needs a display)")
    r.add_argument("--video", metavar="OUT", help="the run as a .gif or .mp4, drawn offscreen (no display needed)")
    r.add_argument("--snapshot", metavar="OUT.png", help="the scene at the end of the run as a PNG")
    r.add_argument("--video-fps", type=float, default=10.0, help="frames per simulated second of --video")
    r.add_argument("--view-size", metavar="WxH", help="picture size of --video/--snapshot (default 480x360)")
    r.add_argument("--log", help="write every tick as JSON lines here")
    r.add_argument("--robot", metavar="BACKEND[:CONFIG]", help="robot backend: sim (default) or ros2, "
                   "optionally with a configuration file (ros2:robots/lbr.yaml)")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=cmd_run)

    ex = _command(sub, "examples", "list the shipped scenarios (gesturefsm run NAME runs one)",
                  "List the scenarios shipped with gesturefsm, each with its one-line description. Run one by "
                  "name from any directory.",
                  ["gesturefsm examples", "gesturefsm run pick_place",
                   "gesturefsm examples --json | jq -r '.examples[].name'"])
    ex.add_argument("--json", action="store_true")
    ex.set_defaults(func=cmd_examples)

    sr = _command(sub, "sim-robot", "the simulated iiwa as a ROS 2 robot over Zenoh (to test a bridge)",
                 "Serve the simulated iiwa as a ROS 2 robot over Zenoh (joint states out, commands in), to test "
                 "the ros2 backend or a bridge without an arm. Needs the ros2 extra.",
                 ["gesturefsm sim-robot --ros2 --seconds 30",
                  "gesturefsm sim-robot --ros2 --config robots/lbr.yaml --endpoint tcp/127.0.0.1:7447"])
    sr.add_argument("--ros2", action="store_true", required=True, help="speak ROS 2 over Zenoh (the only way)")
    sr.add_argument("--scene", help="the scene to simulate (default: the shipped scenes/all_tasks.yaml)")
    sr.add_argument("--config", help="ROS 2 robot configuration (YAML); default: lbr_fri_ros2_stack's names")
    sr.add_argument("--endpoint", help="Zenoh endpoint to listen on (default: the configuration's)")
    sr.add_argument("--seconds", type=float, help="stop after this long (default: until Ctrl-C)")
    sr.add_argument("--gui", action="store_true", help="show pybullet's window")
    sr.add_argument("--json", action="store_true")
    sr.set_defaults(func=cmd_sim_robot)

    ec = _command(sub, "robot-echo", "print what travels to and from a ROS 2 arm (for setting one up)",
                 "Print what travels to and from a ROS 2 arm on the configured topics, to check a setup before "
                 "driving it. Needs the ros2 extra.",
                 ["gesturefsm robot-echo --ros2 --config robots/lbr.yaml --seconds 5"])
    ec.add_argument("--ros2", action="store_true", required=True, help="listen over Zenoh (the only way)")
    ec.add_argument("--config", help="ROS 2 robot configuration (YAML)")
    ec.add_argument("--endpoint", help="Zenoh endpoint to connect to (default: the configuration's)")
    ec.add_argument("--scene", help="also show this scene's object poses")
    ec.add_argument("--seconds", type=float, default=10.0)
    ec.add_argument("--json", action="store_true")
    ec.set_defaults(func=cmd_robot_echo)

    st = _command(sub, "study", "run N seeded operators and report the user-study tables",
                 "Run many seeded simulated operators of varied skill through a scenario, in parallel, and report "
                 "the user-study tables (success, task time, detections per gesture, errors). SCENARIO is a file "
                 "or a shipped example's name.",
                 ["gesturefsm study button --operators 20 --skills novice,default,expert",
                  "gesturefsm study examples/pick_place.yaml --operators 4 --workers 2 --json",
                  "gesturefsm study button --hands ../shared/data/mmhgr "
                  "--hands-labels examples/labels/mmhgr_hands.yaml"])
    st.add_argument("scenario", help="a scenario file, or a shipped example's name (button)")
    st.add_argument("--operators", type=count(1), default=20, help="simulated operators (one run each)")
    st.add_argument("--skills", default="default", help="comma-separated skills to draw from "
                    "(novice, default, expert)")
    st.add_argument("--seed", type=count(0), default=0, help="first operator seed")
    st.add_argument("--workers", type=count(0), default=0, help="local worker processes (default 0: the cores)")
    st.add_argument("--ray", metavar="ADDRESS", help="run on a Ray cluster ('local' starts one on this machine)")
    st.add_argument("--hands", metavar="DIR", help="real recorded hands for the operators' poses: one person's "
                    "folder, or a dataset (a row per person)")
    st.add_argument("--hands-labels", metavar="MAP", help="label map: dataset label -> pose the operator shows")
    st.add_argument("--hands-users", metavar="U1,U2", help="only these people of --hands")
    st.add_argument("--model", metavar="MODEL_DIR", help="a trained static model in place of the scenario's "
                    "recognizer (never one trained on the people of --hands)")
    st.add_argument("--json", action="store_true")
    st.set_defaults(func=cmd_study)

    db = _command(sub, "dashboard", "the terminal dashboard (textual): the demo, a scenario, a replay, a Leap",
                 "The terminal dashboard: hand view, gestures, state, robot, safety and the event log, live, with "
                 "pages to configure, record and evaluate. Keys 1-4 switch pages, e is E-STOP, ? helps.",
                 ["gesturefsm dashboard",
                  "gesturefsm dashboard --scenario drawer",
                  "gesturefsm dashboard --file run.npz",
                  "gesturefsm dashboard --source webcam"])
    db.add_argument("--source", default="synthetic", metavar="SOURCE",
                    help="synthetic (the demo), replay, leap, video (--file), webcam[:INDEX]")
    db.add_argument("--file", help="replay this recording (or play this video) instead of the synthetic demo")
    _add_camera_args(db)
    db.add_argument("--scenario", help="a scenario file: its scene, behaviour, models and operator")
    db.add_argument("--scene")
    db.add_argument("--behaviour")
    db.add_argument("--robot", metavar="BACKEND[:CONFIG]", help="robot backend: sim (default) or ros2[:CONFIG]")
    db.set_defaults(func=cmd_dashboard)

    d = _command(sub, "diagram", "draw a behaviour's state machine",
                 "Draw a behaviour's state machine: mermaid text (.md), or an image (.svg, .png) with graphviz "
                 "installed.",
                 ["gesturefsm diagram behaviours/thesis.yaml -o thesis.md",
                  "gesturefsm diagram behaviours/thesis.yaml -o thesis.svg"])
    d.add_argument("behaviour", help="the behaviour file (YAML) to draw")
    d.add_argument("-o", "--out", required=True, help="out.md (mermaid), out.svg or out.png (graphviz)")
    d.add_argument("--scene", help="scene whose objects and workspaces the behaviour may name")
    d.add_argument("--json", action="store_true")
    d.set_defaults(func=cmd_diagram)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "recording", None):
        args.file = args.recording
    try:
        return args.func(args)
    except OptionError as e:      # the library names its option; the flag is the CLI's to name
        print(f"--{e.option.replace('_', '-')}: {e.message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except GesturefsmError as e:
        print(f"{e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
