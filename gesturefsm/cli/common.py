"""What every command shares: output (--json), exit codes, argument groups, sources, datasets."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path


from gesturefsm.errors import ConfigError, OptionError

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def emit(args, human: str, obj: dict) -> None:
    """Human text, and with ``--json`` the one JSON object: then stdout holds only the JSON
    (pipe it into jq) and the human text goes to stderr."""
    as_json = getattr(args, "json", False)
    if human:
        print(human, file=sys.stderr if as_json else sys.stdout)
    if as_json:
        print(json.dumps(obj))


class Parser(argparse.ArgumentParser):
    """argparse with our one-line usage errors (``gesturefsm run: --seed: must be >= 0, got -5``)."""

    def error(self, message: str):
        """Exit 2 with the one line ``PROG: MESSAGE`` on stderr."""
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


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None


def positive(text: str) -> float:
    """An argparse type: a finite number above zero."""
    v = _number(text)
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return v


def rate(text: str) -> float:
    """An argparse type: a number from 0 to 1."""
    v = _number(text)
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"must be from 0 to 1, got {text}")
    return v


def output_file(path: str, flag: str = "--out") -> Path:
    """``path`` as a file to write, checked before any work: not a folder, its folder creatable,
    and no new folder at the filesystem root (a mistyped ``/nonexistent/dir/x.png`` would litter it)."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"{path} is a folder; give a file name", flag)
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError(f"{parent} is a file, not a folder", flag)
            if parent != p.parent and parent == Path(parent.anchor) and p.is_absolute():
                raise ConfigError(f"no folder {p.parent} (make it first: gesturefsm makes none at the root)", flag)
            break
    return p


def open_output(path: str, flag: str):
    """``path`` checked as :func:`output_file`, its folder made, opened for writing text."""
    p = output_file(path, flag)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        return open(p, "w")
    except OSError as e:
        raise ConfigError(f"cannot write {path}: {e.strerror}", flag) from None


def output_folder(path: str, flag: str = "--out") -> Path:
    """``path`` as a folder to write files into, checked before any work: not a file, creatable."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{path} is a file; give a folder", flag)
    output_file(str(p / "file"), flag)
    return p


def output_model(path: str, overwrite: bool = False, flag: str = "--out") -> Path:
    """``path`` as a model folder to write, checked before any training: not a file, and not a
    model already (its card.json) unless ``overwrite``: a trained model is never lost silently."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{path} is a file; a model is a folder", flag)
    if (p / "card.json").exists() and not overwrite:
        raise ConfigError(f"{path} holds a model already; --overwrite replaces it", flag)
    output_file(str(p / "card.json"), flag)  # its folder can be made
    return p


# -- observers ----------------------------------------------------------------

# the flags that each ask for an observer of the same name, in the order their lines are told
OBSERVER_FLAGS = ("rerun", "video", "snapshot", "log", "lerobot")


def add_observe_arg(p: argparse.ArgumentParser) -> None:
    """``--observe NAME[:FILE]``, again for more: any registered observer, a plugin's too
    (``gesturefsm plugins`` lists them)."""
    p.add_argument(
        "--observe",
        action="append",
        default=[],
        metavar="NAME[:FILE]",
        help="one more observer by name, writing FILE (a plugin's too: gesturefsm plugins lists them)",
    )


def observer_specs(args) -> list:
    """The :class:`~gesturefsm.observers.ObserverSpec` each observer flag the command has and
    was given asks for (``--rerun``, ``--video``, ``--snapshot``, ``--log``; ``--video-fps`` and
    ``--view-size`` their options; ``--observe NAME:FILE`` any registered one), each output checked
    before any work: a bad path costs no run."""
    from gesturefsm.errors import RegistryError
    from gesturefsm.observers import ObserverSpec, check_observer

    specs = []
    for text in getattr(args, "observe", None) or []:
        name, _, file = text.partition(":")
        try:
            spec = ObserverSpec(name, file or None, {}, flag="--observe")
            if file:
                output_file(file, "--observe")
            check_observer(spec)
        except RegistryError as e:
            raise OptionError("observe", str(e)) from None
        specs.append(spec)
    for name in OBSERVER_FLAGS:
        file = getattr(args, name, None)
        if not file:
            continue
        if name not in ("rerun", "lerobot"):  # those check their own (a .rrd; a dataset folder)
            output_file(file, f"--{name}")
        options = {}
        if name in ("video", "snapshot") and getattr(args, "view_size", None):
            w, _, h = args.view_size.partition("x")
            try:
                options = {"width": int(w), "height": int(h)}
            except ValueError:
                raise ConfigError(f"--view-size is WIDTHxHEIGHT, got {args.view_size!r}", "--view-size") from None
        if name == "video":
            options["fps"] = args.video_fps
        spec = ObserverSpec(name, file, options)
        check_observer(spec)
        specs.append(spec)
    return specs


# -- sources ------------------------------------------------------------------


def add_source_args(p: argparse.ArgumentParser, default: str = "synthetic") -> None:
    """The options choosing where frames come from (``--source``, ``--file``, ``--script``, ...)."""
    p.add_argument(
        "--source",
        default=default,
        metavar="SOURCE",
        help="where frames come from: synthetic, replay, leapjs or video (--file), leap, webcam[:INDEX] (default: %(default)s)",
    )
    p.add_argument("--file", help="recording to replay (native .npz or leapjs .json), or a video file")
    p.add_argument("--script", help="synthetic hand script (YAML); default: every shipped gesture")
    p.add_argument("--seed", type=count(0), default=0, help="human-variability seed of the synthetic hand")
    p.add_argument("--realtime", action="store_true", help="pace frames at their recorded timing")
    p.add_argument(
        "--filter",
        help="position filter, e.g. one-euro:min_cutoff=1,beta=5, or none (camera sources filter by default)",
    )
    add_camera_args(p)


def add_camera_args(p: argparse.ArgumentParser) -> None:
    """The camera sources' options: placement, mirroring, hand size (m), field of view, width, model, complexity."""
    g = p.add_argument_group("camera sources (video, webcam; docs/camera.md)")
    g.add_argument(
        "--placement",
        choices=["desk", "above"],
        default="desk",
        help="desk: in front of the user, facing them (default); above: looking down",
    )
    g.add_argument("--mirrored", action="store_true", help="the images are a mirrored (selfie) view")
    g.add_argument(
        "--hand-size",
        type=float,
        default=None,
        metavar="M",
        help="your wrist to middle-finger knuckle in metres, for depth (default: an average adult's)",
    )
    g.add_argument("--hfov", type=float, default=None, metavar="DEG", help="the camera's horizontal field of view")
    g.add_argument(
        "--camera-width",
        type=int,
        default=640,
        metavar="PX",
        help="images are scaled to this width before detection (0: as recorded)",
    )
    g.add_argument(
        "--mp-model",
        metavar="FILE",
        help="a MediaPipe hand_landmarker.task (for mediapipe wheels without the bundled legacy model)",
    )
    g.add_argument(
        "--complexity",
        type=int,
        choices=[0, 1],
        default=1,
        help="MediaPipe's hand model: 0 lite (faster), 1 full (default; docs/camera.md has both rates)",
    )


def source_spec(args, reconnect: bool = False):
    """The :class:`~gesturefsm.hand.source.SourceSpec` the command line declares: ``--source``
    (``webcam:INDEX`` names the camera; a ``--file`` alone picks video or replay by its suffix),
    the synthetic hand's script and seed, the camera options and ``--filter``. An unknown source
    is a :class:`ConfigError` at ``--source`` naming the closest one."""
    from gesturefsm.errors import RegistryError
    from gesturefsm.hand.source import SourceSpec, file_source, source_builder

    name, _, arg = (getattr(args, "source", None) or "synthetic").partition(":")
    try:
        source_builder(name)
    except RegistryError as e:
        raise ConfigError(str(e), "--source") from None
    if arg and name != "webcam":
        raise ConfigError(f"only webcam takes an index (webcam:1), got {args.source!r}", "--source")
    try:
        index = int(arg) if arg else 0
    except ValueError:
        raise ConfigError(f"webcam index must be a number, got {arg!r}", "--source") from None
    file = getattr(args, "file", None)
    if name == "synthetic" and file:
        name = file_source(file)
    width = getattr(args, "camera_width", 640)
    return SourceSpec(
        name=name,
        file=file,
        script=getattr(args, "script", None),
        seed=getattr(args, "seed", 0),
        realtime=bool(getattr(args, "realtime", False)),
        index=index,
        reconnect=reconnect,
        camera=camera_config(args),
        model=getattr(args, "mp_model", None),
        width=(width or None) if name == "video" else (width or 640),
        complexity=getattr(args, "complexity", 1),
        filter=getattr(args, "filter", None),
    )


def camera_config(args):
    """The camera geometry the command line declares."""
    from gesturefsm.hand.camera import CameraConfig

    kw = {"placement": getattr(args, "placement", "desk"), "mirrored": bool(getattr(args, "mirrored", False))}
    if getattr(args, "hand_size", None) is not None:
        kw["hand_size_m"] = args.hand_size
    if getattr(args, "hfov", None) is not None:
        kw["hfov_deg"] = args.hfov
    return CameraConfig(**kw)


def open_source(args, reconnect: bool = False):
    """The source the command line asks for."""
    from gesturefsm.hand.source import open_source as open_spec

    return open_spec(source_spec(args, reconnect))


def filter_factory(args, src=None):
    """The position filter of ``--filter``; else the source's own default (camera sources filter)."""
    from gesturefsm.hand.source import filter_spec

    spec = filter_spec(getattr(args, "filter", None), src)
    return spec.factory() if spec is not None else None


# -- commands -----------------------------------------------------------------


def data_files(args, users: str | None = None, exclude: str | None = None):
    """The dataset files the flags select, each read with progress on stderr (many files take minutes)."""
    from gesturefsm.hand.dataset import scan, select_users
    from gesturefsm.progress import track

    from gesturefsm.hand.shrec import listing_of

    classes = getattr(args, "classes", None)
    is_shrec = Path(args.data).is_dir() and listing_of(args.data) is not None
    if classes is not None and not is_shrec:
        raise ConfigError(
            f"only for SHREC'17 / DHG folders (with a *_gestures.txt listing); {args.data} has none", "--classes"
        )
    if is_shrec:
        args.classes = classes or 14  # what the model card records
    files = select_users(scan(args.data, classes or 14), users, exclude)
    return track(files, f"reading {args.data}", unit="files")


def print_report(args, report, title: str, tail: str = "", unit: str = "frames") -> None:
    """Emit a confusion report (human text, or JSON with ``--json``); with ``--plot``, draw it too.
    ``unit``: what was judged one by one (frames, or recordings for dynamic models)."""
    if args.plot:
        report.plot(args.plot, title)
    extra = report.extra
    human = f"{title}\n{report.text()}"
    if extra.get("accuracy_judged") is not None:
        human += (
            f"\nabstained (unknown) {extra['abstention_rate']:.1%}; "
            f"accuracy on judged {unit} {extra['accuracy_judged']:.1%}"
        )
    emit(args, human + (f"\n{tail}" if tail else ""), report.as_dict())


def add_data_args(p: argparse.ArgumentParser) -> None:
    """The dataset options: ``--data``, label map, classes, gesture file, users and side."""
    p.add_argument("--data", required=True, help="dataset folder DIR/<user>/<label>[#variant]-<rep>.<ext>")
    p.add_argument("--labels", help="YAML map of dataset labels to gesture names or none")
    p.add_argument(
        "--classes",
        type=int,
        choices=[14, 28],
        help="SHREC'17 / DHG folders: the 14 gestures or the 28 (gesture x one finger / whole hand); "
        "default 14, or a model's own",
    )
    p.add_argument("--gestures", help="gesture file (default: the shipped gestures/thesis.yaml)")
    p.add_argument("--users", help="only these users (comma-separated)")
    p.add_argument("--exclude-users", help="leave these users out (comma-separated)")
    p.add_argument("--side", choices=["left", "right"], default="right")


def add_dynamic_args(p: argparse.ArgumentParser) -> None:
    """The dynamic-model options: method, distance, neighbours, DTW band, minimum probability, cut."""
    # no choices here: the method and distance registries live with the models (importing them at
    # parse time costs every command seconds); the library names a misspelt one, with a suggestion
    p.add_argument(
        "--method",
        default="knn",
        help="dynamic: knn (each with each), sample, promp-mean (thesis "
        "methods 1-3), promp (likelihood), net (a network on hand21 landmarks) or ensemble "
        "(knn with exact DTW and net, their log-probabilities weighted)",
    )
    p.add_argument("--distance", default="dtw", help="dynamic template methods' distance: dtw, fastdtw, euclidean")
    p.add_argument("--k", type=int, default=1, help="dynamic knn: neighbours per class")
    p.add_argument("--band", type=float, default=0.1, help="DTW band half-width as a fraction of the length")
    p.add_argument("--min-prob", type=float, help="dynamic: unknown under this top probability")
    p.add_argument("--cut", default="auto", help="dynamic: gesture window auto, all, labels or motion")


def _parent(add) -> argparse.ArgumentParser:
    parent = argparse.ArgumentParser(add_help=False)
    add(parent)
    return parent


def command(
    sub, name: str, help: str, description: str, examples: list[str], json: bool = True, source: bool = False
) -> argparse.ArgumentParser:
    """A subcommand whose ``--help`` says what it does and shows how it is used; ``json``: it takes
    ``--json``, ``source``: it reads frames from a source (the shared parent parsers)."""
    import textwrap

    parents = ([_parent(add_source_args)] if source else []) + ([_parent(add_json)] if json else [])
    return sub.add_parser(
        name,
        help=help,
        description=textwrap.fill(description, 88),
        parents=parents,
        epilog="examples:\n" + "\n".join(f"  {e}" for e in examples),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def add_robot_arg(p: argparse.ArgumentParser) -> None:
    """``--robot BACKEND[:CONFIG]``, its help naming every registered backend (a plugin's too)."""
    from gesturefsm.robot.robotspec import robots

    names = robots().names()
    p.add_argument(
        "--robot",
        metavar="BACKEND[:CONFIG]",
        help=f"robot backend: {', '.join(names)} (default: {names[0]}), optionally with a configuration file "
        "(ros2:robots/lbr.yaml)",
    )


def add_arm_arg(p: argparse.ArgumentParser) -> None:
    """``--arm NAME|FILE``: the arm that runs it (``gesturefsm arms`` lists the shipped ones)."""
    p.add_argument(
        "--arm", metavar="NAME|FILE", help="the arm: a shipped one (gesturefsm arms lists them) or an arm file"
    )


def arm_option(args) -> str | None:
    """``--arm``'s value, checked: a shipped arm's name or an arm file; else a one-line error at ``--arm``."""
    value = getattr(args, "arm", None)
    if value is None:
        return None
    from gesturefsm.errors import ConfigError, OptionError
    from gesturefsm.robot.armfile import load_arm

    try:
        load_arm(value)
    except ConfigError as e:
        if e.file is None:
            raise OptionError("arm", e.message) from None
        raise
    return value


def add_json(p: argparse.ArgumentParser) -> None:
    """``--json``: one JSON object on stdout, the human text on stderr."""
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout (human text to stderr)")
