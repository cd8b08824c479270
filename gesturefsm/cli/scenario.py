"""Scenarios: run one headless (the main job), list the shipped ones, run user studies."""

from __future__ import annotations

import os
import sys
from pathlib import Path


from gesturefsm.errors import ConfigError
from gesturefsm.cli.common import (
    EXIT_FAILED,
    EXIT_OK,
    add_arm_arg,
    arm_option,
    emit,
    count,
    command,
    add_observe_arg,
    add_robot_arg,
    observer_specs,
    rate,
)


def cmd_run(args) -> int:
    """Run a scenario headless; exit 0 when every criterion holds, 1 otherwise."""
    from gesturefsm.runs.runner import run
    from gesturefsm.scenario.spec import load_scenario

    if (
        args.gui
        and sys.platform.startswith("linux")
        and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    ):
        raise ConfigError("needs a display (DISPLAY is not set): run without --gui, headless", "--gui")
    from gesturefsm import shipped

    observers = observer_specs(args)  # before the run: a bad path costs no run
    sc = load_scenario(shipped.scenario(args.scenario), arm_option(args))
    for spec in observers:  # a LeRobot episode's task is the scenario's description
        if spec.name == "lerobot":
            spec.options.setdefault("task", sc.description or Path(sc.path).stem)
    robot = None
    if args.robot:
        from gesturefsm.robot.robotspec import robot_from_cli

        robot = robot_from_cli(args.robot)
    tty = sys.stderr.isatty() and not args.json

    def progress(t):
        if tty:
            print(f"\r  {t:6.1f} s simulated", end="", file=sys.stderr, flush=True)

    r = run(
        sc, seed=args.seed, realtime=args.realtime, gui=args.gui, progress=progress, robot=robot, observers=observers
    )
    if tty:
        print(file=sys.stderr)
    for line in r.wrote:
        print(line, file=sys.stderr)
    lines = [
        f"{'PASS' if r.success else 'FAIL'} {sc.path} ({r.arm['name']}): {r.sim_s:.1f} s simulated in {r.wall_s:.2f} s "
        f"({r.sim_s / max(r.wall_s, 1e-9):.0f}x real time), stopped: {r.stopped}"
    ]
    for o in r.criteria + r.failed_by:
        lines.append(f"  [{'ok' if o.ok else 'FAILED' if o.checked else 'NOT CHECKED'}] {o.criterion}: {o.why}")
    lines.append(f"  gestures detected: {', '.join(f'{k} {v}' for k, v in sorted(r.gestures.items())) or 'none'}")
    lines.append(f"  safety events: {', '.join(f'{e} at {t:.1f} s' for t, e in r.safety_events) or 'none'}")
    if r.task_s is not None:
        lines.append(f"  task time: {r.task_s:.1f} s")
    emit(args, "\n".join(lines), r.as_dict())
    return EXIT_OK if r.success else EXIT_FAILED


def cmd_study(args) -> int:
    """Many seeded operators of varied skill: the thesis's user-study tables (7.3-7.5)."""
    from gesturefsm.progress import reporter
    from gesturefsm.runs.study import run_study, study_text
    from gesturefsm.scenario.spec import load_scenario

    from gesturefsm import shipped

    path = str(shipped.scenario(args.scenario))
    sc = load_scenario(path, arm_option(args))  # bad files fail here, before any worker starts
    if args.gestures:
        sc.use_gestures(args.gestures)
    if args.rerun:
        from gesturefsm.observers.rerun_recording import import_rerun

        import_rerun()
        try:
            os.makedirs(args.rerun, exist_ok=True)
        except OSError as e:
            raise ConfigError(f"{args.rerun}: {e.strerror}", "--rerun") from None
    out = run_study(
        path,
        args.operators,
        workers=args.workers,
        ray_address=args.ray,
        skills=args.skills.split(","),
        seed0=args.seed,
        hands=args.hands,
        hands_labels=args.hands_labels,
        model=args.model,
        gestures=args.gestures,
        hands_users=args.hands_users.split(",") if args.hands_users else None,
        progress=reporter("study", "runs"),
        snapshots=args.snapshots,
        rerun=args.rerun,
        arm=arm_option(args),
        lerobot=args.lerobot,
    )
    below = args.min_success is not None and out["success_rate"] < args.min_success
    human = study_text(out)
    if args.min_success is not None:
        out["min_success"] = args.min_success
        human += f"\nsuccess {out['success_rate']:.1%} {'<' if below else '>='} the {args.min_success:.1%} asked for"
    emit(args, human, out)
    return EXIT_FAILED if below else EXIT_OK


def cmd_examples(args) -> int:
    """List the shipped scenarios: ``gesturefsm run NAME`` runs one."""
    from gesturefsm import shipped

    found = shipped.examples()
    width = max(len(e.name) for e in found)
    human = "\n".join(f"{e.name:{width}s}  {e.description}" for e in found)
    human += f"\n(in {shipped.folder() / 'examples'}; run one: gesturefsm run NAME)"
    emit(
        args, human, {"examples": [{"name": e.name, "path": str(e.path), "description": e.description} for e in found]}
    )
    return EXIT_OK


def register(sub) -> None:
    """Add this module's commands to the ``gesturefsm`` parser."""
    r = command(
        sub,
        "run",
        "run a scenario headless (the main job)",
        "Run a scenario headless: its scene, behaviour and recognizer with a simulated operator, until "
        "its script ends or time runs out; print each success criterion. Exit 0 when all hold, 1 when one"
        " fails. SCENARIO is a file or a shipped example's name (gesturefsm examples).",
        [
            "gesturefsm run pick_place",
            "gesturefsm run examples/drawer.yaml --log run.jsonl --json",
            "gesturefsm run pick_place --video run.gif --snapshot end.png",
            "gesturefsm run pick_place --rerun run.rrd",
        ],
    )
    r.add_argument("scenario", help="a scenario file, or a shipped example's name (pick_place)")
    r.add_argument("--seed", type=count(0), help="operator seed (default: the scenario's)")
    add_arm_arg(r)
    r.add_argument("--realtime", action="store_true", help="pace the run at real time")
    r.add_argument("--gui", action="store_true", help="show pybullet's window (needs a display)")
    r.add_argument("--video", metavar="OUT", help="the run as a .gif or .mp4, drawn offscreen (no display needed)")
    r.add_argument("--snapshot", metavar="OUT.png", help="the scene at the end of the run as a PNG")
    r.add_argument("--video-fps", type=float, default=10.0, help="frames per simulated second of --video")
    r.add_argument("--view-size", metavar="WxH", help="picture size of --video/--snapshot (default 480x360)")
    r.add_argument("--log", help="write every tick as JSON lines here")
    r.add_argument("--rerun", metavar="OUT.rrd", help="record the run for Rerun's viewer (gesturefsm view OUT.rrd)")
    r.add_argument("--lerobot", metavar="DIR", help="append the run as an episode of the LeRobot dataset (v3.0) in DIR")
    add_observe_arg(r)
    add_robot_arg(r)
    r.set_defaults(func=cmd_run)

    ex = command(
        sub,
        "examples",
        "list the shipped scenarios (gesturefsm run NAME runs one)",
        "List the scenarios shipped with gesturefsm, each with its one-line description. Run one by "
        "name from any directory.",
        ["gesturefsm examples", "gesturefsm run pick_place", "gesturefsm examples --json | jq -r '.examples[].name'"],
    )
    ex.set_defaults(func=cmd_examples)

    st = command(
        sub,
        "study",
        "run N seeded operators and report the user-study tables",
        "Run many seeded simulated operators of varied skill through a scenario, in parallel, and report "
        "the user-study tables (success, task time, detections per gesture, errors). SCENARIO is a file "
        "or a shipped example's name.",
        [
            "gesturefsm study button --operators 20 --skills novice,default,expert",
            "gesturefsm study examples/pick_place.yaml --operators 4 --workers 2 --json",
            "gesturefsm study button --operators 3 --snapshots ends/",
            "gesturefsm study button --operators 3 --rerun runs/",
            "gesturefsm study button --operators 4 --min-success 0.75",
            "gesturefsm study button --hands ../shared/data/mmhgr --hands-labels examples/labels/mmhgr_hands.yaml",
            "gesturefsm study pick_place --hands ../shared/data/mmhgr/user_15 --hands-labels "
            "examples/labels/mmhgr_hands.yaml --gestures user_15.yaml",
        ],
    )
    st.add_argument("scenario", help="a scenario file, or a shipped example's name (button)")
    st.add_argument("--operators", type=count(1), default=20, help="simulated operators (one run each)")
    st.add_argument("--skills", default="default", help="comma-separated skills to draw from (novice, default, expert)")
    st.add_argument("--seed", type=count(0), default=0, help="first operator seed")
    add_arm_arg(st)
    st.add_argument("--workers", type=count(0), default=0, help="local worker processes (default 0: the cores)")
    st.add_argument("--ray", metavar="ADDRESS", help="run on a Ray cluster ('local' starts one here)")
    st.add_argument(
        "--hands",
        metavar="DIR",
        help="real recorded hands for the operators' poses: one person's folder, or a dataset (a row per person)",
    )
    st.add_argument("--hands-labels", metavar="MAP", help="label map: dataset label -> pose the operator shows")
    st.add_argument("--hands-users", metavar="U1,U2", help="only these people of --hands")
    st.add_argument(
        "--gestures",
        metavar="FILE",
        help="a gesture file in place of the behaviour's (e.g. one calibrated to the person: gesturefsm calibrate)",
    )
    st.add_argument(
        "--model",
        metavar="MODEL_DIR",
        help="a trained static model in place of the scenario's "
        "recognizer (never one trained on the people of --hands)",
    )
    st.add_argument(
        "--snapshots",
        metavar="DIR",
        help="a PNG of each run's scene at its end, drawn offscreen: DIR/[PERSON-]SEED-pass|fail.png",
    )
    st.add_argument(
        "--rerun",
        metavar="DIR",
        help="a Rerun recording of each run: DIR/[PERSON-]SEED-pass|fail.rrd (gesturefsm view FILE)",
    )
    st.add_argument(
        "--lerobot",
        metavar="DIR",
        help="every run an episode of the LeRobot dataset (v3.0) in DIR, appended in the operators' order",
    )
    st.add_argument(
        "--min-success",
        type=rate,
        metavar="RATE",
        help="exit 1 when the success rate is below RATE (0-1), e.g. 0.95 in CI; without it a study only reports",
    )
    st.set_defaults(func=cmd_study)
