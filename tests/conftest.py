import os
from pathlib import Path

import pytest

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


# modules whose costly module-scoped fixture is made once for all their tests: on one worker
ONE_WORKER = {
    "test_camera_video.py": "the video through MediaPipe",
    "test_deterministic.py": "four synthetic performances",
    "test_install.py": "the wheel in a venv",
    "test_learned_live.py": "the synthetic poses and a BNN trained on them",
    "test_shrec_net.py": "the trained net",
}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Keep each module of :data:`ONE_WORKER` on one pytest-xdist worker (``--dist loadgroup``)."""
    for item in items:
        if item.path.name in ONE_WORKER:
            item.add_marker(pytest.mark.xdist_group(item.path.stem))


@pytest.fixture(scope="session")
def data_dir() -> Path:
    if not DATA.is_dir():
        pytest.skip("../shared/data is not next to the repository")
    return DATA


def at(folder: Path, message: str) -> str:
    """``"f.yaml:12: text"`` -> the message as users see it for a file in ``folder``."""
    name, rest = message.split(":", 1)
    return f"{folder / name}:{rest}"
