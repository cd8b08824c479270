"""``gesturefsm plugins``: every extensible kind's names and the distribution each came from."""

from __future__ import annotations

import sys

from gesturefsm.cli.common import EXIT_FAILED, EXIT_OK, command, emit


def cmd_plugins(args) -> int:
    """List every registry's names by entry-point group, where each came from and whether it
    loads; a plugin that fails to import or claims a taken name is one line, and exit 1."""
    from gesturefsm.plugins import report

    rows, problems = report()
    lines, group = [], None
    for r in rows:
        if r.group != group:
            group = r.group
            lines.append(f"{group}:")
        state = f"  FAILED: {r.error}" if r.error else ""
        lines.append(f"  {r.name:28s} {r.origin:18s} {r.ref or ''}{state}")
    for p in problems:
        if not any(r.error == p for r in rows):
            lines.append(f"refused: {p}")
    out = {"plugins": [r.as_dict() for r in rows], "problems": problems}
    emit(args, "\n".join(lines), out)
    for p in problems:
        print(f"plugins: {p}", file=sys.stderr)
    return EXIT_FAILED if problems else EXIT_OK


def register(sub) -> None:
    """Add this module's commands to the ``gesturefsm`` parser."""
    p = command(
        sub,
        "plugins",
        "list the sources, backends, observers, recognizers, conditions and arms, and their plugins",
        "List every extensible kind by entry-point group (gesturefsm.sources, gesturefsm.backends, "
        "gesturefsm.observers, gesturefsm.recognizers, gesturefsm.conditions, gesturefsm.arms): each "
        "name, the distribution it came from and its module:attr. Each is imported to say whether it "
        "loads; a plugin that fails, or claims a name already taken, is one line and exit 1.",
        ["gesturefsm plugins", "gesturefsm plugins --json"],
    )
    p.set_defaults(func=cmd_plugins)
