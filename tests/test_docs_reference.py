"""The reference pages name every command and every YAML key the loaders accept.

The keys are found in the loaders' own code: every ``Doc.check_keys(...)`` call under
gesturefsm/, its argument resolved statically (string literals, module constants, the local
names it is built from), so a key added to a loader without a line in docs/reference/ fails
here, naming the loader's file and line.
"""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "gesturefsm"
REFERENCE = ROOT / "docs" / "reference"

# argument expressions no static rule can follow: (module, expression) -> the keys it holds
_DYNAMIC = {
    ("gesturefsm.recognize.rules.gestureset", "det.PARAMS"): lambda mod: sorted(
        {k for name in mod.DETECTORS.names() for k in mod.DETECTORS.get(name).PARAMS}
    ),
}


def _module_name(path: Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts)


def _assignments(func: ast.AST) -> dict[str, ast.expr]:
    """The function's local names and the expression each was last assigned."""
    out = {}
    for node in ast.walk(func):
        if isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name):
                    out[t.id] = node.value
    return out


def _strings(value) -> set[str]:
    if isinstance(value, str):
        return {value}
    if isinstance(value, dict):
        return {k for k in value if isinstance(k, str)}
    if isinstance(value, (list, tuple, set, frozenset)):
        return {v for v in value if isinstance(v, str)}
    return set()


def _keys(expr: ast.expr, mod, local: dict[str, ast.expr], seen: frozenset = frozenset()) -> set[str]:
    """Every key ``expr`` can hold: its string literals, the module constants it names (a dict's
    keys; a dict indexed by a local: all its values), and the locals it is built from."""
    source = ast.unparse(expr)
    if (mod.__name__, source) in _DYNAMIC:
        return set(_DYNAMIC[(mod.__name__, source)](mod))
    if isinstance(expr, ast.Subscript):
        try:
            table = eval(ast.unparse(expr.value), vars(mod))  # a module constant indexed by a local
        except NameError:
            table = None
        if isinstance(table, dict):
            return {k for v in table.values() for k in _strings(v)}
    if isinstance(expr, (ast.Name, ast.Attribute)):
        try:
            return _strings(eval(source, vars(mod)))
        except (NameError, AttributeError):
            pass
        if isinstance(expr, ast.Name) and expr.id in local and expr.id not in seen:
            return _keys(local[expr.id], mod, local, seen | {expr.id})
        return set()
    out = set()
    for child in ast.iter_child_nodes(expr):
        if isinstance(child, ast.Constant) and isinstance(child.value, str):
            out.add(child.value)
        elif isinstance(child, ast.expr):
            out |= _keys(child, mod, local, seen)
        elif isinstance(child, ast.comprehension):
            out |= _keys(child.iter, mod, local, seen)
    return out


def loader_keys() -> dict[str, list[str]]:
    """``{key: ["gesturefsm/robot/scene.py:140", ...]}`` for every key a loader accepts."""
    found: dict[str, list[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text())
        calls = [
            (func, node)
            for func in ast.walk(tree)
            if isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef))
            for node in ast.walk(func)
            if isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "check_keys"
            and node.args
        ]
        if not calls:
            continue
        mod = importlib.import_module(_module_name(path))
        for func, call in calls:
            keys = _keys(call.args[0], mod, _assignments(func))
            assert keys, f"{path.relative_to(ROOT)}:{call.lineno}: no keys found in {ast.unparse(call.args[0])}"
            for k in keys:
                found.setdefault(k, []).append(f"{path.relative_to(ROOT)}:{call.lineno}")
    return found


def reference_text() -> str:
    return "\n".join(p.read_text() for p in sorted(REFERENCE.rglob("*.md")))


def test_the_loaders_keys_are_found():
    keys = loader_keys()
    # one key of each loader, so a resolver that silently finds nothing fails here
    for k in ("table", "transitions", "hold_events", "hands_labels", "max_tool_speed", "patience", "refractory"):
        assert k in keys, k


def test_every_key_the_loaders_accept_is_in_the_reference():
    text = reference_text()
    named = set(re.findall(r"`(?:[\w.]+\.)?(\w+)`", text))  # `key`, or the end of a path `twist.units`
    missing = [f"{where[0]}: {k!r}" for k, where in sorted(loader_keys().items()) if k not in named]
    assert not missing, "keys a loader accepts that no page under docs/reference/ names (as `key`):\n" + "\n".join(
        missing
    )


def test_every_command_is_in_the_cli_reference():
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import cli_reference
    finally:
        sys.path.pop(0)
    from gesturefsm.cli import build_parser

    page = (REFERENCE / "cli.md").read_text()
    names = [full for full, _ in cli_reference.commands(build_parser())]
    assert len(names) >= 15
    for full in names:
        assert f"## `{full}`" in page, f"docs/reference/cli.md has no section for {full}"


def test_the_cli_reference_is_what_the_parser_says():
    r = subprocess.run(
        [sys.executable, "tools/cli_reference.py", "--check"], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0, r.stderr + "\n(regenerate the page: python tools/cli_reference.py)"
