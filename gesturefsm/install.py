"""How to install what a command lacks, said the way gesturefsm itself was installed.

A clone installed editable (``pip install -e .``) is told ``pip install -e '.[ros2]'``; an
installed wheel is told ``pip install 'gesturefsm[ros2]'``, since it has no ``.`` to install
from. torch has its own line: a bare ``pip install torch`` fetches a CUDA build of some GB,
while the CPU build, enough for everything here, comes from PyTorch's CPU index.
"""

from __future__ import annotations

from pathlib import Path

TORCH = (
    "pip install torch==2.13.0 (with no NVIDIA GPU, the CPU build: "
    "pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu)"
)

# a module a command imports -> the extra of pyproject.toml that brings it
EXTRAS = {
    "zenoh": "ros2",
    "rosbags": "ros2",
    "mediapipe": "webcam",
    "cv2": "webcam",
    "ray": "cluster",
    "rerun": "viz",
    "sklearn": "bench",  # the benches' own: model families to compare with, listening sockets
    "psutil": "bench",
    "av": "dataset",
    "pyarrow": "dataset",
}


def editable() -> bool:
    """True when gesturefsm runs from a source tree (a clone, installed editable or not): its
    package folder sits beside pyproject.toml. A wheel's sits in site-packages, which has none."""
    return (Path(__file__).resolve().parents[1] / "pyproject.toml").is_file()


def extra(name: str) -> str:
    """The pip command that brings the extra ``name`` (ros2, webcam, cluster, viz) to this install."""
    return f"pip install -e '.[{name}]'" if editable() else f"pip install 'gesturefsm[{name}]'"


def missing_module(module: str) -> str | None:
    """What to say when ``module`` cannot be imported, or None for a module no extra brings."""
    top = module.split(".")[0]
    if top == "torch":
        return f"gesturefsm needs torch: {TORCH}"
    if top in EXTRAS:
        return f"this needs {top}: {extra(EXTRAS[top])}"
    return None
