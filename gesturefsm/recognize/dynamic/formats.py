"""Every saved dynamic-model format and its loader: templates or ProMPs (model.py), the landmark
network (net.py), their ensemble (ensemble.py).

The registry sits above the three modules it names, so none of them imports it: an
ensemble loads its members with their own modules' loaders, and the templates model
knows nothing of the network. Every kind answers ``classes`` and
``predict(tracks) -> Prediction``.
"""

from __future__ import annotations

from pathlib import Path

from gesturefsm.errors import content_errors
from gesturefsm.recognize import modelcard
from gesturefsm.recognize.dynamic import ensemble, model, net
from gesturefsm.registry import Registry

# card format -> its loader, ``load(model_dir)``
KINDS: Registry = Registry("dynamic model format")
KINDS.register(model.FORMAT, model.load_templates)
KINDS.register(net.FORMAT, net.load)
KINDS.register(ensemble.FORMAT, ensemble.load)


def is_dynamic(model_dir: str | Path) -> bool:
    """Whether a model folder holds a dynamic model of any kind (templates, ProMPs, a network, an ensemble)."""
    return modelcard.format_of(model_dir) in KINDS


@content_errors()
def load(model_dir: str | Path):
    """A saved dynamic model of any kind in :data:`KINDS`, by its card's format (a folder of no known
    kind is refused as the templates' loader refuses it: its format named)."""
    fmt = modelcard.format_of(model_dir)
    return KINDS.get(fmt)(model_dir) if fmt in KINDS else model.load_templates(model_dir)
