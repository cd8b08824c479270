"""Every kind of live recognizer, by the name a model card gives it: the parts it contributes.

A kind is named by a model card's ``format`` (``gesturefsm-static-model``,
``gesturefsm-dynamic-net``, ...), or ``deterministic`` for the gesture file's own
rules, which need no model. Given the model folder, a kind gives :class:`Parts`: a
pose namer, motion namers, or both; what it leaves out is the rules'. Adding a kind
is one builder and its entry point in ``gesturefsm.recognizers`` (named as the card's format):

.. code-block:: python

    def my_model_parts(model_dir: Path | None) -> Parts:
        model = load(model_dir)
        return Parts(poses=lambda gestures: MyPoses(model, gestures))

    # pyproject.toml: [project.entry-points."gesturefsm.recognizers"]
    # my-model = "my_package.live:my_model_parts"
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from gesturefsm.recognize.composed import MotionFactory, PoseFactory
from gesturefsm.registry import Registry

RULES = "deterministic"  # the gesture file alone, as a scenario's ``recognizer:`` says it


@dataclass(frozen=True)
class Parts:
    """What one kind gives a frame recognizer; None: that part is another kind's (the rules')."""

    poses: PoseFactory | None = None
    motions: tuple[MotionFactory, ...] | None = None

    def over(self, base: Parts) -> Parts:
        """These parts in place of ``base``'s, and ``base``'s where these have none."""
        return Parts(
            self.poses if self.poses is not None else base.poses,
            self.motions if self.motions is not None else base.motions,
        )


# kind name -> its builder, ``parts(model_dir)`` (the rules are given no folder)
RECOGNIZERS: Registry[Callable[[Path | None], Parts]] = Registry("recognizer kind", "gesturefsm.recognizers")


def kind(name: str) -> Callable[[Path | None], Parts]:
    """The builder of kind ``name``; else a :class:`~gesturefsm.errors.RegistryError` naming the
    closest kind and every known one. Only that kind's module is imported (the learned kinds
    import torch, seconds; the rules cost nothing more)."""
    return RECOGNIZERS.get(name)
