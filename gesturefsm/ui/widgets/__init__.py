"""The dashboard's widgets: one module a panel of the main page, each defining ``PANEL``.

A page's layout is a tuple of panel names (``Dashboard.MAIN_PAGE``); :func:`panel` finds
the class by its module's name, so a new panel is one module here and one name there.
"""

from __future__ import annotations

import importlib
import pkgutil

from gesturefsm.ui.widgets.panel import Panel


def names() -> list[str]:
    """The panels there are: the modules of this package that define ``PANEL``."""
    return sorted(m.name for m in pkgutil.iter_modules(__path__) if hasattr(_module(m.name), "PANEL"))


def _module(name: str):
    return importlib.import_module(f"{__name__}.{name}")


def panel(name: str) -> type[Panel]:
    """The panel class of module ``name`` (``hand`` -> :class:`~gesturefsm.ui.widgets.hand.HandPanel`);
    an unknown name says which is closest."""
    from gesturefsm.errors import OptionError
    from gesturefsm.registry import did_you_mean

    modules = [m.name for m in pkgutil.iter_modules(__path__)]
    cls = getattr(_module(name), "PANEL", None) if name in modules else None
    if cls is None:
        raise OptionError("panel", f"no dashboard panel {name!r}{did_you_mean(name, names())}")
    return cls
