import os
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest
from filelock import FileLock

# torch (and OpenBLAS) on one thread in the tests and the commands they start, before torch is
# imported: their tensors are small, and on shared cores (a loaded machine, or two pytest-xdist
# workers on two cores) two threads waiting on each other made a BNN frame 10x slower (measured:
# 7 ms on one thread, 78 ms on two); OMP_NUM_THREADS set by the caller wins
os.environ.setdefault("OMP_NUM_THREADS", "1")

SHARED = Path(__file__).resolve().parents[1] / ".." / "shared"
DATA = SHARED / "data"


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config: pytest.Config) -> None:
    """The whole suite (``python -m pytest -q``, no paths given) runs on every core, up to 4, with
    pytest-xdist when it is installed (the dev extra): it is many minutes of independent, mostly
    CPU-bound tests. Named files or tests run in this one process as before; ``-n N`` chooses,
    ``-n 0`` or ``-p no:xdist`` keeps the whole suite in one process (``--pdb`` and ``--co`` do
    too). Tests sharing a costly module fixture stay on one worker (``--dist loadgroup``,
    :data:`ONE_WORKER`)."""
    if not config.pluginmanager.hasplugin("xdist") or hasattr(config, "workerinput"):
        return
    if config.option.numprocesses is not None or config.option.usepdb or config.option.collectonly:
        return
    if getattr(getattr(config, "args_source", None), "name", None) != "TESTPATHS":  # no paths were named
        return
    cores = min(len(os.sched_getaffinity(0)), 4)
    if cores < 2:
        return
    config.option.numprocesses = cores
    if config.option.dist == "no":
        config.option.dist = "loadgroup"


# modules whose costly module-scoped fixture (named, and what it makes) is made once for the tests
# using it: those tests on one worker, the module's other tests free to go to any
ONE_WORKER = {
    "test_camera_video.py": ("video", "the video through MediaPipe"),
    "test_deterministic.py": ("performances", "four synthetic performances"),
    "test_learned_live.py": ("poses", "the synthetic poses and a BNN trained on them"),
}


def _group(item: pytest.Item) -> str | None:
    """The pytest-xdist group of ``item``: its module's, if it uses the module's costly fixture."""
    fixture, _ = ONE_WORKER.get(item.path.name, (None, None))
    return item.path.stem if fixture in getattr(item, "fixturenames", ()) else None


# where the last run's durations are kept (pytest's cache), to start the longest tests first next time
DURATIONS = "gesturefsm/durations"


def _expected_s(item: pytest.Item, last: dict[str, float]) -> float:
    """How long ``item`` is expected to take: the last run's time, else a guess from its ``slow`` mark."""
    if item.nodeid in last:
        return last[item.nodeid]
    return 30.0 if item.get_closest_marker("slow") else 0.5


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Keep the tests sharing a costly fixture of :data:`ONE_WORKER` on one pytest-xdist worker
    (``--dist loadgroup``), and order the tests longest first (a group by its sum): the workers take
    them in this order, so a minute-long test that starts last no longer leaves one worker running
    alone at the end."""
    cache = getattr(config, "cache", None)
    last = cache.get(DURATIONS, {}) if cache is not None else {}
    groups: dict[str, float] = {}
    for item in items:
        if group := _group(item):
            item.add_marker(pytest.mark.xdist_group(group))
            groups[group] = groups.get(group, 0.0) + _expected_s(item, last)
    # stable: ties keep their order, and a group's tests stay together
    items.sort(key=lambda item: -groups[g] if (g := _group(item)) else -_expected_s(item, last))


# each test's setup, call and teardown time in this run (in the controller it sees every worker's reports)
_TIMES: dict[str, float] = {}


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    """Add up each test's time for :func:`pytest_sessionfinish`."""
    _TIMES[report.nodeid] = _TIMES.get(report.nodeid, 0.0) + report.duration


def pytest_unconfigure(config: pytest.Config) -> None:
    """Keep this run's durations for the next run's order (merged, so a partial run forgets nothing)."""
    cache = getattr(config, "cache", None)
    if cache is None or not _TIMES or hasattr(config, "workerinput"):
        return
    cache.set(DURATIONS, {**cache.get(DURATIONS, {}), **{k: round(v, 2) for k, v in _TIMES.items()}})


def made_once(tmp_path_factory: pytest.TempPathFactory, name: str, make: Callable[[Path], None]) -> Path:
    """A folder ``make`` fills once for the whole run, shared by every pytest-xdist worker.

    The first worker to ask makes it under a lock in the run's common temporary folder; the
    others wait for it and reuse it. A ``make`` that fails leaves no folder behind, so each
    worker that asks fails the same way (no test passes on half a folder)."""
    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent  # the run's folder, above this worker's own
    out = base / f"once-{name}"
    with FileLock(str(out) + ".lock"):
        if not (out / ".done").is_file():
            shutil.rmtree(out, ignore_errors=True)
            out.mkdir(parents=True)
            try:
                make(out)
            except BaseException:
                shutil.rmtree(out, ignore_errors=True)
                raise
            (out / ".done").touch()
    return out


@pytest.fixture(scope="session")
def data_dir() -> Path:
    if not DATA.is_dir():
        pytest.skip("../shared/data is not next to the repository")
    return DATA


def at(folder: Path, message: str) -> str:
    """``"f.yaml:12: text"`` -> the message as users see it for a file in ``folder``."""
    name, rest = message.split(":", 1)
    return f"{folder / name}:{rest}"
