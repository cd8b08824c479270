"""Write docs/reference/cli.md from the ``gesturefsm`` argument parser, so the page cannot drift
from the commands.

    python tools/cli_reference.py            # rewrite the page
    python tools/cli_reference.py --check    # exit 1 when the page is stale

Each command gets its one-line summary, its description, its usage, a table of its arguments
(type, default, choices) and the examples of its ``--help``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

PAGE = Path(__file__).resolve().parents[1] / "docs" / "reference" / "cli.md"

HEADER = """# Command line

Every `gesturefsm` command, its arguments and examples. This page is generated from the
parser by `python tools/cli_reference.py`; a test fails when it is stale, so it says what
`gesturefsm COMMAND --help` says.

Conventions shared by every command: `--json` prints one JSON object on stdout (human text
goes to stderr); exit codes are 0 success, 1 a check or scenario failed, 2 bad input or usage
(one line `file:line: message` on stderr), 130 interrupted.
"""


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The parser's subcommands by name, in the order they were added (aliases left out)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            out: dict[str, argparse.ArgumentParser] = {}
            for name, sub in action.choices.items():
                if sub not in out.values():
                    out[name] = sub
            return out
    return {}


def _summaries(parser: argparse.ArgumentParser) -> dict[str, str]:
    """Each subcommand's one-line ``help``."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return {a.dest: a.help or "" for a in action._choices_actions}
    return {}


def commands(parser: argparse.ArgumentParser, prefix: str = "gesturefsm") -> list[tuple[str, argparse.ArgumentParser]]:
    """Every command, nested ones too, as ``("gesturefsm train static", parser)``, depth first."""
    out = []
    for name, sub in _subcommands(parser).items():
        full = f"{prefix} {name}"
        out.append((full, sub))
        out += commands(sub, full)
    return out


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _argument_rows(parser: argparse.ArgumentParser) -> list[str]:
    formatter = parser._get_formatter()
    rows = []
    for a in parser._actions:
        if isinstance(a, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        name = ", ".join(f"`{s}`" for s in a.option_strings) or f"`{a.metavar or a.dest}`"
        if a.option_strings and a.nargs != 0:
            meta = formatter._format_args(a, formatter._get_default_metavar_for_optional(a))
            name += f" `{meta}`"
        default = ""
        if (
            a.default not in (None, False, argparse.SUPPRESS)
            and a.nargs != 0
            and not isinstance(a, argparse._VersionAction)
        ):
            default = f"`{a.default}`"
        choices = ", ".join(f"`{c}`" for c in a.choices) if a.choices else ""
        helptext = formatter._expand_help(a) if a.help and a.help != argparse.SUPPRESS else ""
        if a.required and a.option_strings:
            helptext = "required. " + helptext
        rows.append(f"| {name} | {_cell(helptext)} | {default} | {choices} |")
    return rows


def render() -> str:
    """The whole page, as the parser describes the commands now."""
    os.environ["COLUMNS"] = "100"  # argparse wraps usage to the terminal: fix it for a stable page
    from gesturefsm.cli import build_parser

    root = build_parser()
    summaries = {root.prog: root.description or ""}
    parts = [HEADER, "| command | what it does |", "| --- | --- |"]
    listed = commands(root)
    for full, sub in listed:
        parent = full.rsplit(" ", 1)[0]
        parent_parser = root if parent == "gesturefsm" else dict(listed)[parent]
        summaries[full] = _summaries(parent_parser).get(full.rsplit(" ", 1)[1], "")
        anchor = full.replace(" ", "-")
        parts.append(f"| [`{full}`](#{anchor}) | {_cell(summaries[full])} |")
    parts.append("")
    for full, sub in listed:
        parts += [f"## `{full}`", ""]
        if sub.description:
            parts += [sub.description.strip(), ""]
        parts += ["```text", sub.format_usage().strip(), "```", ""]
        rows = _argument_rows(sub)
        if rows:
            parts += ["| argument | what it is | default | choices |", "| --- | --- | --- | --- |", *rows, ""]
        head, _, body = (sub.epilog or "").partition("\n")
        if head == "examples:" and body.strip():
            parts += ["```bash", *(line.strip() for line in body.splitlines() if line.strip()), "```", ""]
    return "\n".join(parts).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    """Rewrite the page, or with ``--check`` exit 1 when it differs from what the parser gives."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 when the page is stale; write nothing")
    args = ap.parse_args(argv)
    text = render()
    if args.check:
        if not PAGE.is_file() or PAGE.read_text() != text:
            print(f"{PAGE}: stale; run python tools/cli_reference.py", file=sys.stderr)
            return 1
        return 0
    PAGE.parent.mkdir(parents=True, exist_ok=True)
    PAGE.write_text(text)
    print(f"wrote {PAGE}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
