"""The docs site builds with no warning, lists every page, and its generated pages are fresh;
the README stays a front door."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def nav_pages(nav) -> list[str]:
    """Every page file the nav of mkdocs.yml names."""
    out = []
    for item in nav:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        out += nav_pages(value) if isinstance(value, list) else [value]
    return out


def test_every_page_is_in_the_nav_and_every_nav_entry_is_a_page():
    nav = nav_pages(yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"])
    pages = sorted(str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md"))
    assert sorted(set(nav)) == sorted(nav), "a page listed twice in the nav"
    assert [p for p in nav if not (DOCS / p).is_file()] == [], "nav entries with no page"
    assert [p for p in pages if p not in nav] == [], "pages missing from the nav of mkdocs.yml"


@pytest.mark.skipif(
    importlib.util.find_spec("material") is None, reason="mkdocs-material (the docs extra) is not installed"
)
def test_the_site_builds_strictly(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"},
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert (tmp_path / "site" / "reference" / "cli" / "index.html").is_file()


def test_the_figures_page_and_the_readme_table_are_made_from_the_bench_results():
    r = subprocess.run(
        [sys.executable, "bench/figures.py", "--check"], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0, r.stderr + "(regenerate: python bench/figures.py)"


def test_the_readme_is_a_front_door():
    readme = (ROOT / "README.md").read_text()
    lines = readme.splitlines()
    assert 100 <= len(lines) <= 300, len(lines)
    assert max(len(line) for line in lines) <= 300
    for link in re.findall(r"\]\((docs/[^)#]+)", readme):
        assert (ROOT / link).is_file(), f"README links to {link}, which does not exist"


def test_the_figures_page_says_met_or_missed_from_the_goal_and_names_the_machine(tmp_path):
    sys.path.insert(0, str(ROOT / "bench"))
    try:
        import figures
    finally:
        sys.path.pop(0)
    assert figures.verdict(0.97, ">= 0.95") == "met" and figures.verdict(17.3, ">= 30") == "**missed**"
    assert figures.verdict(0.9, "thesis: 0.84") == ""  # an anchor, not a bound
    doc = {
        "bench": "demo",
        "command": "python bench/demo.py",
        "date": "2026-01-01",
        "quick": False,
        "machine": {"cores": 2, "machine": "x86_64", "python": "3.11", "python_loop_ns": 212.5},
        "figures": {"task": {"success_rate": 0.95}, "ms_p50": 1.5},
        "goals": {"task.success_rate": ">= 0.9", "ms_p50": "<= 1"},
        "notes": {"ms_p50": "a shared machine"},
    }
    (tmp_path / "demo.json").write_text(json.dumps(doc))
    (tmp_path / "quick.json").write_text(json.dumps({**doc, "bench": "quick", "quick": True}))
    page = figures.page(figures.results(tmp_path))
    assert "| `task.success_rate` | 95.0% | >= 90% | met | `python bench/demo.py` | 212.5 ns, 2 cores |" in page
    assert "| `ms_p50` | 1.5 (a shared machine) | <= 1 | **missed** |" in page
    assert "## quick" not in page  # quick runs are never figures
