"""The terminal dashboard."""

from __future__ import annotations

import sys


from gesturefsm.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_OK,
    add_arm_arg,
    add_camera_args,
    arm_option,
    command,
    add_observe_arg,
    add_robot_arg,
    observer_specs,
    source_spec,
)


def cmd_dashboard(args) -> int:
    """The terminal dashboard: the shipped demo (synthetic hand), a scenario, a recording, or a live Leap.
    A bad file or a missing device is shown in the app."""
    from gesturefsm.ui.dashboard import Dashboard, build

    source = source_spec(args, reconnect=True)
    robot = None
    if args.robot:
        from gesturefsm.robot.robotspec import robot_from_cli

        robot = robot_from_cli(args.robot)
    from gesturefsm import shipped

    scenario = str(shipped.scenario(args.scenario)) if args.scenario else None
    observers = observer_specs(args)
    loop, what, problem = build(
        source,
        args.file,
        scenario,
        args.scene,
        args.behaviour,
        robot=robot,
        observers=observers,
        models=args.model,
        arm=arm_option(args),
    )
    app = Dashboard(loop, what, problem=problem)
    app.run()
    if loop is not None:
        for line in loop.finish_observers():
            print(line, file=sys.stderr)
    if app.exit_problem:  # said in the app; the shell hears it too, after q
        print(f"dashboard: {app.exit_problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return EXIT_OK


def register(sub) -> None:
    """Add this module's commands to the ``gesturefsm`` parser."""
    db = command(
        sub,
        "dashboard",
        "the terminal dashboard (textual): the demo, a scenario, a replay, a Leap",
        "The terminal dashboard: hand view, gestures, state, robot, safety and the event log, live, with "
        "pages to configure, record and evaluate. Keys 1-4 switch pages, e is E-STOP, ? helps.",
        [
            "gesturefsm dashboard",
            "gesturefsm dashboard --scenario drawer",
            "gesturefsm dashboard --file run.npz",
            "gesturefsm dashboard --source webcam",
            "gesturefsm dashboard --scenario drawer --rerun session.rrd",
            "gesturefsm dashboard --scenario pick_place --arm panda",
        ],
        json=False,
    )
    db.add_argument(
        "--source",
        default="synthetic",
        metavar="SOURCE",
        help="synthetic (the demo), replay, leapjs or video (--file), leap, webcam[:INDEX]",
    )
    db.add_argument("--file", help="replay this recording (or play this video) instead of the synthetic demo")
    add_camera_args(db)
    db.add_argument("--scenario", help="a scenario file: its scene, behaviour, models and operator")
    db.add_argument("--scene")
    db.add_argument(
        "--model",
        metavar="MODEL_DIR",
        action="append",
        default=[],
        help="a trained static or dynamic model folder in place of that part of the rules (again for both)",
    )
    db.add_argument("--behaviour")
    add_robot_arg(db)
    db.add_argument("--rerun", metavar="OUT.rrd", help="record the session for Rerun's viewer (gesturefsm view)")
    add_observe_arg(db)
    add_arm_arg(db)
    db.set_defaults(func=cmd_dashboard)
