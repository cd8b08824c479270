"""Every public function, class and public method of the package says what it is or does."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "gesturefsm"


def lacking_docstrings(package: Path) -> list[str]:
    """``path:line name`` of each public top-level function or class, and each public method of a
    public class, that has no docstring (public: the name does not start with ``_``)."""
    out = []
    for p in sorted(package.rglob("*.py")):
        where = p.relative_to(package.parent)
        for node in ast.parse(p.read_text()).body:
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) or node.name.startswith("_"):
                continue
            if not ast.get_docstring(node):
                out.append(f"{where}:{node.lineno} {node.name}")
            if isinstance(node, ast.ClassDef):
                for m in node.body:
                    if (
                        isinstance(m, (ast.FunctionDef, ast.AsyncFunctionDef))
                        and not m.name.startswith("_")
                        and not ast.get_docstring(m)
                    ):
                        out.append(f"{where}:{m.lineno} {node.name}.{m.name}")
    return out


def test_the_check_finds_what_lacks_a_docstring(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "mod.py").write_text(
        'def said():\n    """Said."""\n\n\ndef bare():\n    pass\n\n\n'
        'def _private():\n    pass\n\n\nclass Thing:\n    """A thing."""\n\n'
        "    def method(self):\n        pass\n\n    def _helper(self):\n        pass\n"
    )
    assert lacking_docstrings(pkg) == ["pkg/mod.py:5 bare", "pkg/mod.py:16 Thing.method"]


def test_every_public_function_class_and_method_has_a_docstring():
    missing = lacking_docstrings(PACKAGE)
    assert not missing, f"{len(missing)} without a docstring:\n" + "\n".join(missing)
