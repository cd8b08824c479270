"""Recognizers: train learned models, evaluate any recognizer on a dataset, tune gesture thresholds."""

from __future__ import annotations

import sys
from pathlib import Path


from gesturefsm.errors import ConfigError
from gesturefsm.cli.common import (
    EXIT_OK,
    emit,
    count,
    data_files,
    print_report,
    add_data_args,
    add_dynamic_args,
    command,
    output_file,
    output_model,
    positive,
)


def _load_eval_data(args, gs):
    from gesturefsm.hand.dataset import load_label_map
    from gesturefsm.learn.evaluate import prepare

    files = data_files(args, args.users, args.exclude_users)
    return prepare(files, load_label_map(args.labels), set(gs.names))


def cmd_train(args) -> int:
    """Train a learned static recognizer and save it (safetensors + card)."""
    from gesturefsm.hand.dataset import load_label_map
    from gesturefsm.progress import epochs
    from gesturefsm.recognize.static import model as staticmodel
    from gesturefsm.recognize.static.data import load_static

    if args.init and (args.what != "dynamic" or args.method != "net"):
        raise ConfigError("only the landmark network starts from a model (train dynamic --method net)", "--init")
    if args.pose and (args.what != "dynamic" or args.method not in ("net", "ensemble")):
        raise ConfigError("the pose stream is the landmark network's (train dynamic --method net)", "--pose")
    if args.members and (args.what != "dynamic" or args.method not in ("net", "ensemble")):
        raise ConfigError(
            "the networks averaged are the landmark network's (train dynamic --method net or ensemble)", "--members"
        )
    if args.weight is not None and (args.what != "dynamic" or args.method != "ensemble"):
        raise ConfigError("--weight is the ensemble's (train dynamic --method ensemble)", "--weight")
    if args.weight is not None and not 0.0 <= args.weight <= 1.0:
        raise ConfigError(f"must be within [0, 1] (the kNN member's share), got {args.weight}", "--weight")
    output_model(args.out, args.overwrite)
    if args.what == "dynamic":
        return _train_dynamic(args, _check_dynamic_args(args))
    files = data_files(args, args.users, args.exclude_users)
    data = load_static(files, load_label_map(args.labels), args.timeseries, feature_set=args.features)
    summary = {
        "data": str(args.data),
        "users": sorted(set(data.users)),
        "timeseries": args.timeseries,
        "seed": args.seed,
    }
    model = staticmodel.train(
        data.x,
        data.labels,
        args.model,
        seed=args.seed,
        epochs=args.epochs,
        progress=epochs(),
        summary=summary,
        feature_set=args.features,
        calibrate_users=data.users if args.calibrate else None,
    )
    model.abstain = staticmodel.Abstain.parse(args.abstain)
    staticmodel.save(model, args.out)
    out = {
        "out": args.out,
        "model": args.model,
        "classes": model.classes,
        "samples": len(data.labels),
        "temperature": float(model.clf.temperature),
        "trained_s": model.card["trained_s"],
    }
    emit(
        args,
        f"trained {args.model} on {len(data.labels)} samples of {len(model.classes)} classes from "
        f"{len(summary['users'])} users in {model.card['trained_s']:.1f} s; wrote {args.out}",
        out,
    )
    return EXIT_OK


def _check_dynamic_args(args):
    """What train dynamic can refuse before reading any data: the method, and the model --init
    starts from (a landmark net, whose shape, pose stream included, fine-tuning keeps). Returns
    that model, loaded (or None)."""
    from gesturefsm.recognize.dynamic import formats as dynamicformats
    from gesturefsm.recognize.dynamic import model as dynamicmodel
    from gesturefsm.registry import did_you_mean

    methods = [*dynamicmodel.METHODS.names(), "net", "ensemble"]
    if args.method not in methods:
        raise ConfigError(
            f"unknown method {args.method!r}{did_you_mean(args.method, methods)} (known: {', '.join(methods)})",
            "--method",
        )
    if not args.init:
        return None
    from gesturefsm.recognize.dynamic import net as dynamicnet

    init = dynamicformats.load(args.init)
    if not isinstance(init, dynamicnet.NetModel):
        raise ConfigError(f"{args.init} is a {init.opts.method} model, not a landmark network", "--init")
    if args.pose and not init.opts.pose:
        raise ConfigError(
            f"the net in {args.init} has no pose stream, and fine-tuning keeps its shape: "
            "train without --init, or start from a net trained with --pose",
            "--pose",
        )
    if init.opts.pose and not args.pose:
        print(f"--init {args.init}: its pose stream comes with it", file=sys.stderr)
    return init


def _dynamic_options(args, **over):
    from gesturefsm.recognize.dynamic.model import Options

    kw = {"method": args.method, "distance": args.distance, "k": args.k, "band": args.band, "seed": args.seed}
    if args.min_prob is not None:
        kw["min_prob"] = args.min_prob
    return Options(**{**kw, **over})


def _load_dynamic_data(args):
    from gesturefsm.hand.dataset import load_label_map
    from gesturefsm.recognize.dynamic.data import load_dynamic

    files = data_files(args, args.users, args.exclude_users)
    return load_dynamic(files, load_label_map(args.labels), None, args.cut)  # the side seen most


def _train_dynamic(args, init=None) -> int:
    """Train a dynamic-gesture model (templates, ProMPs, the net from ``init``, an ensemble) and save it."""
    from gesturefsm.recognize.dynamic import model as dynamicmodel

    if args.model != "gp":
        raise ConfigError("--model is for static models; choose a dynamic one with --method", "--model")
    data = _load_dynamic_data(args)
    summary = {"data": str(args.data), "cut": args.cut, "skipped": data.skipped}
    if args.method == "net":
        return _train_net(args, data, summary, init)
    if args.method == "ensemble":
        return _train_ensemble(args, data, summary)
    model = dynamicmodel.train(data.tracks, data.labels, data.users, opts=_dynamic_options(args), summary=summary)
    dynamicmodel.save(model, args.out)
    what = f"{model.opts.method} ({model.opts.distance})"
    return _trained(args, data, model, what, {"method": model.opts.method, "distance": model.opts.distance})


def _trained(args, data, model, what: str, extra: dict) -> int:
    """Say what a dynamic training made (the same lines for every method)."""
    cal = model.card["calibration"]
    out = {
        "out": args.out,
        **extra,
        "classes": model.classes,
        "samples": len(data.labels),
        "trained_s": model.card["trained_s"],
        **cal,
    }
    held = f"; held-out users {cal['heldout_accuracy']:.1%}" if "heldout_accuracy" in cal else ""
    emit(
        args,
        f"trained {what} on {len(data.labels)} recordings of {len(model.classes)} gestures from "
        f"{len(set(data.users))} users in {model.card['trained_s']:.1f} s{held}; wrote {args.out}",
        out,
    )
    return EXIT_OK


def _train_net(args, data, summary, init=None) -> int:
    """Train the landmark network (recognize/dynamic/net.py) and save it."""
    from gesturefsm.progress import epochs
    from gesturefsm.recognize.dynamic import net as dynamicnet

    kw = {
        "seed": args.seed,
        **({"epochs": args.epochs} if args.epochs else {}),
        **({"min_prob": args.min_prob} if args.min_prob is not None else {}),
        **({"pose": True} if args.pose else {}),
        **({"members": args.members} if args.members else {}),
    }
    if init is not None:  # the --init net, loaded and checked by _check_dynamic_args
        o = init.opts  # the shape must be the pre-trained one's
        kw.update(frames=o.frames, filters=o.filters, hidden=o.hidden, dropout=o.dropout, pose=o.pose)
    model = dynamicnet.train(
        data.tracks,
        data.labels,
        data.users,
        dynamicnet.NetOptions(**kw),
        {**summary, "classes_flag": args.classes, **({"init": str(args.init)} if init else {})},
        progress=epochs(),
        init=init,
    )
    dynamicnet.save(model, args.out)
    n = model.card["parameters"]
    return _trained(args, data, model, f"net ({n} parameters)", {"method": "net", "parameters": n})


def _train_ensemble(args, data, summary) -> int:
    """Train the kNN (DTW) + landmark-network ensemble (recognize/dynamic/ensemble.py) and save it."""
    from gesturefsm.progress import epochs
    from gesturefsm.recognize.dynamic import ensemble
    from gesturefsm.recognize.dynamic import net as dynamicnet

    net_kw = {
        "seed": args.seed,
        "pose": bool(args.pose),
        **({"epochs": args.epochs} if args.epochs else {}),
        "members": args.members or ensemble.NET_MEMBERS,
    }
    model = ensemble.train(
        data.tracks,
        data.labels,
        data.users,
        _dynamic_options(args, method="knn", min_prob=0.5),
        dynamicnet.NetOptions(**net_kw),
        weight=args.weight,
        min_prob=0.5 if args.min_prob is None else args.min_prob,
        summary={**summary, "classes_flag": args.classes},
        progress=epochs(),
    )
    ensemble.save(model, args.out)
    w = model.opts.weights
    what = f"ensemble (kNN {w[0]:.2f} + net {w[1]:.2f})"
    return _trained(args, data, model, what, {"method": "ensemble", "weights": w})


def _eval_dynamic(args, model) -> int:
    from gesturefsm.learn.evaluate import evaluate_dynamic

    data = _load_dynamic_data(args)
    report = evaluate_dynamic(model, data, args.split)
    e = report.extra
    kind = e["method"] if e.get("distance") is None else f"{e['method']} ({e['distance']})"
    print_report(
        args,
        report,
        f"{kind} model {args.model} on {args.data}: {report.total} recordings"
        + (f" ({e['skipped']} files skipped, named above)" if e["skipped"] else ""),
        f"top class (no abstention) {e['accuracy_top']:.1%}"
        + (f", ECE {e['ece']:.3f}" if e["ece"] is not None else "")
        + f", {e['ms_per_query']:.2f} ms per query",
        unit="recordings",
    )
    return EXIT_OK


def _eval_learned(args) -> int:
    from gesturefsm.hand.dataset import load_label_map
    from gesturefsm.learn.evaluate import evaluate_static
    from gesturefsm.recognize.dynamic import formats as dynamicformats
    from gesturefsm.recognize.static import model as staticmodel
    from gesturefsm.recognize.static.data import load_static

    if dynamicformats.is_dynamic(args.model):
        from gesturefsm.hand.shrec import classes_of, listing_of

        model = dynamicformats.load(args.model)
        own = classes_of(model.classes)
        if own is not None and args.classes not in (None, own):
            raise ConfigError(f"the model {args.model} knows SHREC's {own} classes, not {args.classes}", "--classes")
        if own is not None and args.classes is None and listing_of(args.data):
            args.classes = own
        return _eval_dynamic(args, model)
    model = staticmodel.load(args.model)
    files = data_files(args, args.users, args.exclude_users)
    data = load_static(files, load_label_map(args.labels), args.timeseries, feature_set=model.feature_set)
    report = evaluate_static(model, data, args.split)
    e = report.extra
    print_report(
        args,
        report,
        f"{model.kind} model {args.model} on {args.data}: {report.total} samples",
        f"ECE {e['ece']:.3f}, {e['ms_per_frame']:.2f} ms per frame" if e["ece"] is not None else "",
    )
    return EXIT_OK


def cmd_eval(args) -> int:
    """Score a recognizer on a dataset (frame by frame, as live)."""
    from gesturefsm.learn.evaluate import evaluate_deterministic
    from gesturefsm.recognize.rules.gestureset import load_gestures

    if args.model:
        return _eval_learned(args)
    if args.recognizer != "deterministic":
        raise ConfigError(f"recognizer {args.recognizer!r} needs --model MODEL_DIR", "--recognizer")
    gs = load_gestures(args.gestures)
    data = _load_eval_data(args, gs)
    report = evaluate_deterministic(gs, data, args.side)
    print_report(args, report, f"deterministic recognizer ({gs.path}) on {args.data}: {len(data)} recordings")
    return EXIT_OK


def cmd_tune(args) -> int:
    """Grid-search a gesture file's thresholds on (some users of) a dataset; write a tuned copy."""
    import yaml

    from gesturefsm.learn.evaluate import evaluate_deterministic
    from gesturefsm.progress import reporter
    from gesturefsm.recognize.rules.gestureset import load_gestures, parse_gestures
    from gesturefsm.learn.tune import tune

    output_file(args.out)
    gs = load_gestures(args.gestures)
    data = _load_eval_data(args, gs)
    result = tune(
        gs, data, passes=args.passes, side=args.side, workers=args.workers, progress=reporter("tuning", "thresholds")
    )
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    header = (
        f"# tuned by `gesturefsm tune` from {gs.path} on {args.data}"
        f"{' users ' + args.users if args.users else ''}"
        f"{' without ' + args.exclude_users if args.exclude_users else ''}\n"
    )
    Path(args.out).write_text(header + yaml.safe_dump(result.raw, sort_keys=False))
    parse_gestures(result.raw, args.out)
    out = {"before": result.before, "after": result.after, "changes": result.changes, "out": args.out}
    human = f"accuracy on the tuning data: {result.before:.1%} -> {result.after:.1%}; wrote {args.out}\n" + "\n".join(
        f"  {k}: {a} -> {b}" for k, (a, b) in result.changes.items()
    )
    if args.test_users:
        from gesturefsm.hand.dataset import load_label_map
        from gesturefsm.learn.evaluate import prepare

        test = prepare(data_files(args, args.test_users), load_label_map(args.labels), set(gs.names))
        untuned = evaluate_deterministic(gs, test, args.side).accuracy
        tuned = evaluate_deterministic(load_gestures(args.out), test, args.side).accuracy
        out.update({"test_untuned": untuned, "test_tuned": tuned})
        human += f"\non the test users: untuned {untuned:.1%}, tuned {tuned:.1%}"
    emit(args, human, out)
    return EXIT_OK


def cmd_calibrate(args) -> int:
    """Tune a gesture file's thresholds to one person's recorded poses; write the person's copy."""
    import yaml

    from gesturefsm.hand.dataset import check_labels_seen, load_label_map, person_files, select_users
    from gesturefsm.learn.calibrate import (
        CALIBRATION_REACH,
        calibrate,
        person_frames,
        predict,
        scores,
        synthetic_guard,
    )
    from gesturefsm.recognize.rules.gestureset import load_gestures, parse_gestures
    from gesturefsm.yamlio import strip_lines

    output_file(args.out)
    gs = load_gestures(args.gestures)
    files = select_users(person_files(args.data), args.users, args.exclude_users)
    people = sorted({f.user for f in files})
    if len(people) != 1:
        raise ConfigError(
            f"calibration is for one person; this holds {len(people)} ({', '.join(people)}): pick one with --users",
            args.data,
        )
    label_map = load_label_map(args.labels)
    check_labels_seen(label_map, files, args.data, strict=False)
    x, truth = person_frames(files, gs.names, label_map, args.side, args.data)
    missing = [g for g in ("open_hand", "grab") if g in gs.names and g not in set(truth)]
    if len(missing) == 2:
        raise ConfigError(
            "no frames of open_hand nor grab: nothing to calibrate the hand's opening on "
            "(map the poses that show them with --labels)",
            args.data,
        )
    guard = synthetic_guard(seeds=args.guard_seeds) if args.guard_seeds else None
    choice = calibrate(gs.raw, x, truth, guard, reach=CALIBRATION_REACH if args.reach is None else args.reach)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    header = (
        f"# calibrated by `gesturefsm calibrate` from {gs.path} to {people[0]}'s {len(truth)} frames in {args.data}\n"
    )
    Path(args.out).write_text(header + yaml.safe_dump(strip_lines(choice.raw), sort_keys=False))
    parse_gestures(choice.raw, args.out)
    was, now = scores(predict(gs.raw, x), truth), scores(predict(choice.raw, x), truth)
    counts = {g: int((truth == g).sum()) for g in sorted(set(truth))}
    out = {
        "person": people[0],
        "frames": counts,
        "accuracy_before": was["accuracy"],
        "accuracy_after": now["accuracy"],
        "objective_before": choice.before,
        "objective_after": choice.after,
        "changes": {k: list(v) for k, v in choice.changes.items()},
        "missing": missing,
        "out": args.out,
    }
    human = (
        f"{people[0]}: {len(truth)} frames ({', '.join(f'{g} {n}' for g, n in counts.items())})\n"
        f"on these frames (the ones calibrated on): accuracy {was['accuracy']:.1%} -> {now['accuracy']:.1%}; "
        f"wrote {args.out}\n"
        + ("\n".join(f"  {k}: {a} -> {b}" for k, (a, b) in choice.changes.items()) or "  no threshold changed")
    )
    if missing:
        human += f"\nno frames of {', '.join(missing)}: record them too, or their thresholds stay the file's guess"
    emit(args, human, out)
    return EXIT_OK


def register(sub) -> None:
    """Add this module's commands to the ``gesturefsm`` parser."""
    e = command(
        sub,
        "eval",
        "score a recognizer on a dataset: confusion matrix, accuracy",
        "Score a recognizer on a dataset: accuracy, per-class recall, the confusion matrix, how often it "
        "says unknown. The gesture rules by default, or a trained --model; --split users retrains without"
        " each user in turn.",
        [
            "gesturefsm eval --data ../shared/data/mmhgr --labels examples/labels/mmhgr.yaml --json",
            "gesturefsm eval --model gp/ --data ../shared/data/mmhgr --users user_01,user_02 --plot cm.png",
            "gesturefsm eval --model dyn/ --data ../shared/data/guinevere --split users",
        ],
    )
    e.add_argument("--recognizer", default="deterministic", choices=["deterministic", "learned"])
    e.add_argument("--model", help="a trained model folder (gesturefsm train static)")
    e.add_argument("--split", choices=["users"], help="leave-one-user-out: retrain without each user in turn")
    e.add_argument("--timeseries", default="every:10", help="middle, mean or every:K (for recordings)")
    add_data_args(e)
    e.add_argument("--plot", help="save the confusion matrix as a PNG")
    e.add_argument("--cut", default="auto", help="dynamic models: gesture window auto, all, labels or motion")
    e.set_defaults(func=cmd_eval)

    tr = command(
        sub,
        "train",
        "train a learned recognizer (static: gp or bnn; dynamic: DTW templates, ProMP, the landmark net, an ensemble)",
        "Train a learned recognizer and write it as a model folder (weights.safetensors + card.json): "
        "static poses with a GP or a Bayesian network, dynamic gestures with DTW templates, ProMPs or the"
        " landmark network.",
        [
            "gesturefsm train static --model gp --data ../shared/data/mmhgr --exclude-users user_01 --out gp/",
            "gesturefsm train dynamic --data ../shared/data/guinevere --exclude-users 03 --out dyn/",
            "gesturefsm train dynamic --method net --data ../shared/data/shrec17 --epochs 5 --out net/",
        ],
    )
    tr.add_argument("what", choices=["static", "dynamic"], help="static poses or dynamic (moving) gestures")
    tr.add_argument("--model", choices=["gp", "bnn"], default="gp", help="static model kind")
    tr.add_argument(
        "--calibrate",
        action="store_true",
        help="static: fit the softmax temperature on held-out training users (training x2)",
    )
    tr.add_argument(
        "--features",
        choices=["pose_v1", "pose_v2", "pose_hand"],
        default="pose_v1",
        help="static: pose feature set (v2 adds bone directions: more accurate, rejects worse; "
        "pose_hand: nothing that depends on the palm's orientation)",
    )
    add_dynamic_args(tr)
    tr.add_argument("--out", required=True, help="model folder to write (weights.safetensors + card.json)")
    tr.add_argument("--overwrite", action="store_true", help="replace the model already in --out")
    tr.add_argument("--timeseries", default="every:10", help="middle, mean or every:K (for recordings)")
    tr.add_argument("--epochs", type=count(1), help="training epochs (default: the model's)")
    tr.add_argument(
        "--pose",
        action="store_true",
        help="dynamic net: a fourth stream, the landmarks themselves, for gestures told apart by the hand's "
        "orientation (thumbs up / down; guinevere: 84%% against 62%% without, README)",
    )
    tr.add_argument(
        "--init",
        help="dynamic net: start from this trained net's weights, all but the last layer (fine-tuning: "
        "hand21 is every tracker's, e.g. a SHREC'17 net tuned on Leap recordings)",
    )
    tr.add_argument(
        "--members",
        type=count(1),
        help="dynamic net (and the ensemble's net): independently seeded networks averaged (default: "
        "NetOptions.members, 3; the ensemble's net 1: README)",
    )
    tr.add_argument(
        "--weight",
        type=float,
        help="dynamic ensemble: the kNN member's weight in [0, 1], the net's the rest (default: chosen by "
        "leave-one-user-out on --data's users, which trains the members once a user more)",
    )
    tr.add_argument("--seed", type=count(0), default=0, help="random seed of the training")
    tr.add_argument("--abstain", help="unknown when e.g. max_prob=0.6,epistemic=0.3 (default max_prob=0.6)")
    add_data_args(tr)
    tr.set_defaults(func=cmd_train)

    t = command(
        sub,
        "tune",
        "grid-search gesture thresholds on a dataset, write a tuned copy",
        "Search the thresholds of a gesture file for the best frame accuracy on a dataset (coordinate "
        "search over the values), and write the tuned copy; --test-users scores both on users left out.",
        [
            "gesturefsm tune --data ../shared/data/mmhgr --labels examples/labels/mmhgr.yaml "
            "--exclude-users user_01 --test-users user_01 --out tuned.yaml"
        ],
    )
    add_data_args(t)
    t.add_argument("--out", required=True, help="where to write the tuned gesture file")
    t.add_argument("--test-users", help="also score untuned vs tuned on these users")
    t.add_argument("--passes", type=count(1), default=2, help="coordinate-search passes over the thresholds")
    t.add_argument("--workers", type=count(1), default=1, help="score candidates in this many processes")
    t.set_defaults(func=cmd_tune)

    c = command(
        sub,
        "calibrate",
        "tune the gesture thresholds to one person's recorded poses",
        "Tune a gesture file's thresholds to one person's hands from a few recordings of each pose (the "
        "dashboard's record page writes them: DIR/<person>/<label>-<rep>.json; labels are gesture names, "
        "or mapped with --labels, none for a pose that should select nothing). Each threshold moves at most "
        "--reach from the file's, only for a gain of more than one frame, and never so that a textbook "
        "pose of the synthetic hand reads worse. Writes the person's copy of the gesture file.",
        [
            "gesturefsm calibrate --data recordings/alice --out alice.yaml",
            "gesturefsm calibrate --data ../shared/data/mmhgr --users user_15 "
            "--labels examples/labels/mmhgr.yaml --out user_15.yaml --json",
        ],
    )
    add_data_args(c)
    c.add_argument("--out", required=True, help="where to write the person's gesture file")
    c.add_argument("--reach", type=positive, help="how far a threshold may move from the file's (default 0.16)")
    c.add_argument(
        "--guard-seeds",
        type=count(0),
        default=3,
        help="synthetic people whose textbook poses must not read worse (0: no guard)",
    )
    c.set_defaults(func=cmd_calibrate)
