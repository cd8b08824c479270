"""One Euro filtering of hand positions (Casiez, Roussel, Vogel, CHI 2012).

Low jitter when the hand is still, low lag when it moves: the cutoff frequency
rises with the filtered speed. One filter smooths every position of a hand at once.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from gesturefsm.errors import ConfigError, OptionError
from gesturefsm.hand.frame import Hand


def _alpha(cutoff: np.ndarray | float, dt: float) -> np.ndarray | float:
    tau = 1.0 / (2 * np.pi * cutoff)
    return 1.0 / (1.0 + tau / dt)


class OneEuro:
    """Vectorised One Euro filter over arrays of any fixed shape."""

    def __init__(self, min_cutoff: float = 1.0, beta: float = 5.0, d_cutoff: float = 1.0):
        if min_cutoff <= 0 or d_cutoff <= 0 or beta < 0:
            raise ConfigError(
                f"one-euro: min_cutoff and d_cutoff must be > 0 and beta >= 0 (got {min_cutoff}, {d_cutoff}, {beta})"
            )
        self.min_cutoff, self.beta, self.d_cutoff = min_cutoff, beta, d_cutoff
        self._x = None
        self._dx = None
        self._t = None

    def __call__(self, x: np.ndarray, t: float) -> np.ndarray:
        if self._x is None or t <= self._t or not np.isfinite(self._x).all():
            self._x, self._dx, self._t = x.copy(), np.zeros_like(x), t
            return x
        dt = t - self._t
        dx = (x - self._x) / dt
        a_d = _alpha(self.d_cutoff, dt)
        self._dx = a_d * dx + (1 - a_d) * self._dx
        cutoff = self.min_cutoff + self.beta * np.abs(self._dx)
        a = _alpha(cutoff, dt)
        self._x = a * x + (1 - a) * self._x
        self._t = t
        return self._x


class HandFilter:
    """Filters the joints and the palm of one hand (directions and velocity pass through)."""

    def __init__(self, **params):
        self.joints = OneEuro(**params)
        self.palm = OneEuro(**params)

    def __call__(self, hand: Hand, t: float) -> Hand:
        joints = hand.joints
        carp_missing = np.isnan(joints[:, 0]).any()
        if carp_missing:  # filter what exists; NaN would poison the state
            j = joints.copy()
            j[:, 1:] = self.joints(joints[:, 1:], t)
        else:
            j = self.joints(joints, t)
        return replace(hand, joints=j, palm_position=self.palm(hand.palm_position, t))


@dataclass(frozen=True)
class OneEuroConfig:
    """``--filter one-euro[:min_cutoff=1,beta=5,d_cutoff=1]``; positions in metres."""

    min_cutoff: float = 1.0
    beta: float = 5.0
    d_cutoff: float = 1.0

    @classmethod
    def parse(cls, text: str) -> "OneEuroConfig":
        """The config ``--filter`` names; an unknown filter, parameter or value is an error naming it."""
        name, _, rest = text.partition(":")
        if name != "one-euro":
            raise OptionError("filter", f"unknown filter {name!r} (known: one-euro)")
        kw = {}
        for part in filter(None, rest.split(",")):
            key, _, val = part.partition("=")
            if key not in cls.__dataclass_fields__:
                raise ConfigError(
                    f"one-euro has no parameter {key!r} (known: {', '.join(cls.__dataclass_fields__)})", "--filter"
                )
            try:
                kw[key] = float(val)
            except ValueError:
                raise OptionError("filter", f"one-euro {key} must be a number, got {val!r}") from None
        cfg = cls(**kw)
        OneEuro(**kw)  # validate
        return cfg

    def factory(self):
        """A function making a fresh :class:`HandFilter` with these parameters (one a hand)."""
        return lambda: HandFilter(min_cutoff=self.min_cutoff, beta=self.beta, d_cutoff=self.d_cutoff)
