"""The arms this plugin adds, each an arm file (``gesturefsm run pick_place --arm panda_suction``)."""

from pathlib import Path

PANDA_SUCTION = Path(__file__).parent / "arms" / "panda_suction.yaml"
