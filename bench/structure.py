"""The package's structure, read from its imports: circles between modules, and imports between
its parts (a sub-package, or a module directly under gesturefsm/) that run both ways.

    python bench/structure.py [--quick]

Every ``import`` and ``from ... import`` of gesturefsm/, at the top of a module or inside a
function (a lazy import is still a dependency), is an arrow. A circle is a set of modules each
reaching the others; two parts whose modules import each other run both ways, so neither can be
read, tested or replaced without the other. Goals: 0 and 0. The last line is JSON.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

from benchlib import bench_parser, emit

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "gesturefsm"


def module_name(path: Path) -> str:
    """``gesturefsm/robot/ik.py`` as ``gesturefsm.robot.ik`` (a package as its ``__init__``'s name)."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports(path: Path, modules: set[str]) -> set[str]:
    """The gesturefsm modules ``path`` imports (a name imported from a package that is a module of
    it counts as that module)."""
    tree = ast.parse(path.read_text())
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")
                base = ".".join(up[: len(up) - node.level + 1] + ([base] if base else []))
            names = [f"{base}.{a.name}" for a in node.names] + [base]
        else:
            continue
        for name in names:
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name and name != me:
                out.add(name)
    return out


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected sets of more than one node (Tarjan's algorithm, iterative)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter[0]
                    counter[0] += 1
                    stack.append(child)
                    on.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                    break
                if child in on:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    group = []
                    while True:
                        n = stack.pop()
                        on.discard(n)
                        group.append(n)
                        if n == node:
                            break
                    if len(group) > 1:
                        out.append(sorted(group))
    return out


def part(module: str) -> str:
    """The part a module belongs to: its sub-package, or itself directly under gesturefsm/."""
    pieces = module.split(".")
    return ".".join(pieces[:2])


def main() -> None:
    ap = bench_parser(__doc__)
    args = ap.parse_args()
    files = sorted(PACKAGE.rglob("*.py"))
    modules = {module_name(p) for p in files}
    graph = {module_name(p): imports(p, modules) for p in files}
    # a package's __init__ importing its own modules is how a package is made, not a dependency
    graph = {m: {d for d in deps if not d.startswith(m + ".")} for m, deps in graph.items()}
    module_circles = circles(graph)
    parts: dict[str, set[str]] = {}
    for m, deps in graph.items():
        parts.setdefault(part(m), set()).update(part(d) for d in deps if part(d) != part(m))
    part_circles = circles(parts)
    for c in module_circles:
        print("circle of modules: " + " -> ".join(c), file=sys.stderr)
    for c in part_circles:
        print("parts importing each other: " + ", ".join(c), file=sys.stderr)
    figures = {
        "modules": len(modules),
        "imports": sum(len(d) for d in graph.values()),
        "module_circles": len(module_circles),
        "parts": len(parts),
        "part_circles": len(part_circles),
    }
    emit("structure", figures, args, goals={"module_circles": "<= 0", "part_circles": "<= 0"})


if __name__ == "__main__":
    main()
