"""``gesturefsm <command>``: one entry point for every stage, one module a stage.

Conventions: ``--json`` prints one JSON object on stdout (human text goes to stderr); exit 0
success, 1 a check or scenario failed, 2 bad input or usage with one line
``file:line: message`` on stderr, 130 interrupted (Ctrl-C or SIGTERM) with a line saying what was kept.
A reader that closes the pipe early (``| head``) ends the command quietly. Each module here
parses and calls the library: no logic.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from gesturefsm.cli import dashboard, files, hand, learn, plugins, robot, scenario
from gesturefsm.cli.common import EXIT_BAD_INPUT, EXIT_OK, Parser
from gesturefsm.errors import GesturefsmError, OptionError

DESCRIPTION = """Drive a robot arm with hand gestures: hand sources -> features -> recognizers ->
a behaviour state machine -> a simulated KUKA iiwa.

start here:
  gesturefsm run pick_place                    the main job: a simulated operator picks and places a box
  gesturefsm examples                          the shipped scenarios, each run by name
  gesturefsm dashboard                         the live demo in the terminal (1-4 pages, ? help)
  gesturefsm recognize --source webcam         what the recognizer sees in your camera, frame by frame
  gesturefsm check FILE_OR_FOLDER ...          validate YAML files and model folders
  gesturefsm init mine                         a project folder of your own to edit, check and run
every command: gesturefsm COMMAND --help; --json prints one JSON object on stdout.
exit codes: 0 ok, 1 a check or scenario failed, 2 bad input or usage (one line on stderr),
130 interrupted."""

EXIT_INTERRUPTED = 130  # as a shell reports a command ended by SIGINT (128 + 2)

# the flags naming what a command writes, for the line an interruption prints
OUTPUT_FLAGS = ("log", "out", "jsonl", "csv", "video", "snapshot", "snapshots", "plot", "rerun")


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled as Ctrl-C is: the run stops where it is, its observers write what they
    kept (a Rerun recording stays whole), and one line says what was written."""


def _on_sigterm(signum, frame) -> None:
    raise Terminated()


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

    for stage in (hand, files, learn, robot, scenario, dashboard, plugins):
        stage.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run ``gesturefsm`` with ``argv`` (default: the command line); returns the exit code.
    Bad input is one line on stderr and exit 2; bare ``gesturefsm`` prints the commands."""
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    args = parser.parse_args(argv)
    if getattr(args, "recording", None):
        args.file = args.recording
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():  # a signal handler is the main thread's
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    else:
        previous = None
    try:
        code = args.func(args)
        sys.stdout.flush()  # here, where a closed pipe is caught, not at exit
        return code
    except OptionError as e:  # the library names its option; the flag is the CLI's to name
        print(f"--{e.option.replace('_', '-')}: {e.message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except GesturefsmError as e:
        print(f"{e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ModuleNotFoundError as e:
        from gesturefsm.install import missing_module

        hint = missing_module(e.name or "")
        if hint is None:
            raise
        print(hint, file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        # the reader has what it asked for (| head); Python would still flush stdout at exit into
        # the closed pipe and print a traceback, so stdout goes to /dev/null
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_OK
    except KeyboardInterrupt as e:
        how = "terminated (SIGTERM)" if isinstance(e, Terminated) else "interrupted"
        print(f"gesturefsm {args.command}: {how}; {_kept(args)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _kept(args) -> str:
    """What an interrupted command leaves behind: the outputs it names that are on disk."""
    kept = [str(v) for f in OUTPUT_FLAGS if (v := getattr(args, f, None)) and Path(str(v)).exists()]
    return f"kept what was written: {', '.join(kept)}" if kept else "nothing was written"
