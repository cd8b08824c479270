"""The dashboard's keys as a table, made from the bindings themselves so a page cannot drift."""

from __future__ import annotations

NAMES = {"left_square_bracket": "[", "right_square_bracket": "]", "question_mark": "?"}


def key_name(key: str) -> str:
    """A binding's key as a user types it: ``left_square_bracket`` -> ``[``."""
    return ", ".join(NAMES.get(k, k) for k in key.split(","))


def key_rows() -> list[tuple[str, str, str]]:
    """(where, key, what it does) for every binding of the dashboard, its settings and its help:
    each binding's tooltip, else its description."""
    from gesturefsm.ui.dashboard import Dashboard
    from gesturefsm.ui.widgets.help import HelpScreen
    from gesturefsm.ui.widgets.setting import SettingSlider

    rows = []
    for where, owner in (
        ("any page", Dashboard),
        ("a setting (configure page)", SettingSlider),
        ("the help", HelpScreen),
    ):
        for b in owner.BINDINGS:
            rows.append((where, key_name(b.key), b.tooltip or b.description))
    return rows


def key_table() -> str:
    """The keys as a Markdown table (docs/dashboard.md carries it; a test checks it is this)."""
    lines = ["| where | key | what it does |", "| --- | --- | --- |"]
    lines += [f"| {w} | `{k}` | {d} |" for w, k, d in key_rows()]
    return "\n".join(lines)


if __name__ == "__main__":  # python -m gesturefsm.ui.keys: the table for the docs
    print(key_table())
