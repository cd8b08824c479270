"""Files: start a project folder, check YAML files and model folders, draw a behaviour's state machine."""

from __future__ import annotations

import sys


from gesturefsm.cli.common import EXIT_BAD_INPUT, EXIT_OK, emit, command


def cmd_check(args) -> int:
    """Validate files and folders (every YAML file under a folder; model folders by their card);
    every problem is printed as ``file:line: message``, each at its own line, and warnings as
    ``file:line: warning: ...``; then exit 2 if there was a problem (warnings alone pass)."""
    from gesturefsm import shipped
    from gesturefsm.checks import check_paths

    results = check_paths([shipped.checkable(p) for p in args.paths])
    bad = [r for r in results if r.error]
    for r in bad:
        print(r.error, file=sys.stderr)
    warnings = [w for r in results for w in r.warnings]
    for w in warnings:
        print(w, file=sys.stderr)
    human = "\n".join(f"{r.path}: ok ({r.kind})" for r in results if not r.error)
    emit(
        args,
        human,
        {
            "ok": not bad,
            "files": {r.path: r.kind for r in results if not r.error},
            "problems": [r.error for r in bad],
            "warnings": warnings,
        },
    )
    return EXIT_BAD_INPUT if bad else EXIT_OK


def cmd_init(args) -> int:
    """Write a project folder of one's own, started from a shipped example."""
    from gesturefsm.project import init

    pr = init(args.dir, args.from_, force=args.force)
    human = "\n".join(
        [f"wrote {f}" + (f" (yours kept as {pr.replaced[f]})" if f in pr.replaced else "") for f in pr.files]
        + ["next: edit the files (README.md says which does what), then", f"  gesturefsm check {pr.folder}"]
        + [f"  gesturefsm run {pr.scenario}"]
    )
    emit(
        args,
        human,
        {
            "dir": str(pr.folder),
            "example": pr.example,
            "scenario": str(pr.scenario),
            "files": [str(f) for f in pr.files],
            "replaced": {str(f): str(b) for f, b in pr.replaced.items()},
        },
    )
    return EXIT_OK


def cmd_diagram(args) -> int:
    """Draw a behaviour's state machine: .md (mermaid text), .svg/.png (graphviz when installed)."""
    from gesturefsm.machine.diagram import draw

    kind, written = draw(args.behaviour, args.out, scene=args.scene)
    emit(args, f"wrote {written} ({kind})", {"out": written, "format": kind})
    return EXIT_OK


def cmd_view(args) -> int:
    """Open a Rerun recording (``--rerun OUT.rrd``) in Rerun's viewer; exit with the viewer's code."""
    import subprocess

    from gesturefsm.observers.rerun_recording import viewer_command

    cmd = viewer_command(args.recording, web=args.web)
    print(f"opening {args.recording}: {' '.join(cmd)}", file=sys.stderr)
    return subprocess.call(cmd)


def register(sub) -> None:
    """Add this module's commands to the ``gesturefsm`` parser."""
    i = command(
        sub,
        "init",
        "start a project folder of your own: a scenario, behaviour, gestures and scene to edit",
        "Write a folder holding editable copies of a shipped example: its scenario, its behaviour, the "
        "behaviour's gesture file and its scene, each pointing at the copies beside it, and a README "
        "saying what to edit. It checks and runs as it is. A folder that holds anything is refused "
        "unless --force.",
        ["gesturefsm init mine", "gesturefsm init mine --from drawer", "gesturefsm run mine/pick_place.yaml"],
    )
    i.add_argument("dir", help="the folder to write (made if missing; must be empty unless --force)")
    i.add_argument(
        "--from",
        dest="from_",
        default="pick_place",
        metavar="NAME",
        help="the shipped example to start from (gesturefsm examples lists them; default: %(default)s)",
    )
    i.add_argument("--force", action="store_true", help="write into a folder that holds files already")
    i.set_defaults(func=cmd_init)

    c = command(
        sub,
        "check",
        "validate gesture, scene, behaviour, scenario and mapping files, model folders",
        "Check any mix of files and folders: every YAML file under a folder, model folders by their "
        "card.json. Every problem is printed (file:line: message), then the exit code is 2 if there "
        "was any.",
        [
            "gesturefsm check behaviours/ scenes/ gestures/ examples/",
            "gesturefsm check my_behaviour.yaml gp/ dyn/ --json",
        ],
    )
    c.add_argument("paths", nargs="+", help="files and folders to check")
    c.set_defaults(func=cmd_check)

    d = command(
        sub,
        "diagram",
        "draw a behaviour's state machine",
        "Draw a behaviour's state machine: mermaid text (.md), or an image (.svg, .png) with graphviz installed.",
        [
            "gesturefsm diagram behaviours/thesis.yaml -o thesis.md",
            "gesturefsm diagram behaviours/thesis.yaml -o thesis.svg",
        ],
    )
    d.add_argument("behaviour", help="the behaviour file (YAML) to draw")
    d.add_argument("-o", "--out", required=True, help="out.md (mermaid), out.svg or out.png (graphviz)")
    d.add_argument("--scene", help="scene whose objects and workspaces the behaviour may name")
    d.set_defaults(func=cmd_diagram)

    v = command(
        sub,
        "view",
        "open a Rerun recording (run --rerun OUT.rrd) in Rerun's viewer",
        "Open a recording made with --rerun in Rerun's viewer: the arm, the hand and the scene in 3-D, the "
        "gesture series and the machine's state log, on the simulated timeline. The native viewer needs a "
        "display; --web serves the viewer to a browser instead. Exit 2 when there is no viewer (pip install "
        "'gesturefsm[viz]').",
        ["gesturefsm view run.rrd", "gesturefsm view run.rrd --web"],
        json=False,
    )
    v.add_argument("recording", help="a .rrd file")
    v.add_argument("--web", action="store_true", help="serve the web viewer (open the address it prints)")
    v.set_defaults(func=cmd_view)
