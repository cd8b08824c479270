"""``gesturefsm <command>``: one entry point for every stage, one module a stage.

Conventions: ``--json`` prints one JSON object on stdout (human text goes to stderr); exit 0
success, 1 a check or scenario failed, 2 bad input or usage with one line
``file:line: message`` on stderr. Each module here parses and calls the library: no logic.
"""

from __future__ import annotations

import argparse
import sys

from gesturefsm.cli import dashboard, files, hand, learn, robot, scenario
from gesturefsm.cli.common import EXIT_BAD_INPUT, EXIT_FAILED, Parser
from gesturefsm.errors import GesturefsmError, OptionError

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


def build_parser() -> argparse.ArgumentParser:
    """The ``gesturefsm`` parser with every command."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        ver = version("gesturefsm")
    except PackageNotFoundError:
        ver = "unknown (not installed)"
    p = Parser(prog="gesturefsm", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"gesturefsm {ver}")
    sub = p.add_subparsers(dest="command", required=True, metavar="command", parser_class=Parser)

    for stage in (hand, files, learn, robot, scenario, dashboard):
        stage.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run ``gesturefsm`` with ``argv`` (default: the command line); returns the exit code.
    Bad input is one line on stderr and exit 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "recording", None):
        args.file = args.recording
    try:
        return args.func(args)
    except OptionError as e:  # the library names its option; the flag is the CLI's to name
        print(f"--{e.option.replace('_', '-')}: {e.message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except GesturefsmError as e:
        print(f"{e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return EXIT_FAILED
