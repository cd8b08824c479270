"""The arm's measured joint state as a sensor to validate before anything is commanded from it.

A ``JointState`` is only a message: anyone on the Zenoh network can publish one.
Each sample must lie within the joint limits (plus a margin for encoder noise) and
be continuous with the sample before it: no joint faster than the speed limit
times :data:`~gesturefsm.safety_limits.STATE_SPEED_FACTOR`, plus the margin. A
sample that is not is refused, and so is trust in the stream: two publishers on
one topic (the arm and a stranger) alternate and break continuity on every
switch, and either of them may be the arm, so neither is believed until the
stream has been plausible for ``trust_s`` without a break. Until then the arm is
held and nothing new is commanded; the fault names the joint and the value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gesturefsm.safety_limits import STATE_LIMIT_MARGIN_RAD, STATE_SPEED_FACTOR


@dataclass
class Verdict:
    """What one sample was found to be: taken (plausible), and the fault when it was not
    or when it broke the stream's continuity."""

    taken: bool
    fault: str | None = None


class StateGuard:
    """Judges each joint state sample, and whether the stream is trusted (see the module)."""

    def __init__(
        self,
        names: tuple[str, ...],
        lower: np.ndarray,
        upper: np.ndarray,
        max_joint_speed: float,
        trust_s: float,
        margin: float = STATE_LIMIT_MARGIN_RAD,
        speed_factor: float = STATE_SPEED_FACTOR,
    ):
        self.names = names
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.speed = max_joint_speed * speed_factor
        self.trust_s, self.margin = trust_s, margin
        self._prev: tuple[np.ndarray, float] | None = None  # the last sample within the limits
        self._calm_since: float | None = None  # since then, every sample was plausible
        self.faults = 0
        self.last_fault: str | None = None

    def offer(self, q: np.ndarray, now: float) -> Verdict:
        """Judge the sample ``q`` (rad, in the configured joint order) received at ``now`` (s)."""
        out = (q < self.lower - self.margin) | (q > self.upper + self.margin)
        if out.any():
            j = int(np.argmax(out))
            return self._fault(
                now,
                f"{self.names[j]} = {q[j]:.3f} rad, outside its limits [{self.lower[j]:.3f}, {self.upper[j]:.3f}]",
                keep=None,
            )
        if self._prev is not None:
            q0, t0 = self._prev
            allowed = self.speed * max(now - t0, 0.0) + self.margin
            jump = np.abs(q - q0)
            if (jump > allowed).any():
                j = int(np.argmax(jump - allowed))
                return self._fault(
                    now,
                    f"{self.names[j]} jumped {q0[j]:.3f} -> {q[j]:.3f} rad in {1e3 * (now - t0):.1f} ms "
                    f"(at most {allowed:.3f} rad: a second publisher, or not the arm)",
                    keep=(q, now),
                )
        self._prev = (q, now)
        if self._calm_since is None:
            self._calm_since = now
        return Verdict(True)

    def refuse(self, now: float, what: str) -> Verdict:
        """Refuse a sample for a reason of its own (it came from a second publisher): the stream is
        not trusted again until it has been plausible for ``trust_s``."""
        return self._fault(now, what, keep=None)

    def _fault(self, now: float, what: str, keep) -> Verdict:
        self.faults += 1
        self.last_fault = what
        if keep is not None:
            self._prev = keep  # the next sample is judged against this one: alternation stays visible
        self._calm_since = None
        return Verdict(False, what)

    def trusted(self, now: float) -> bool:
        """True once every sample for ``trust_s`` has been plausible (none received: False)."""
        return self._calm_since is not None and now - self._calm_since >= self.trust_s


HANDOVER_S = 0.5  # a publisher silent this long may be replaced (the robot side restarted): never two at once


class OneSender:
    """Whom one topic's samples come from: the first publisher, and after it has been silent
    :data:`HANDOVER_S` the next one (a restarted robot side). Another publisher while the first
    still speaks is a second one (a stranger, or a second controller): said, and not believed.
    Who a sample is from is what it says (:func:`~gesturefsm.robot.ros2.link.sender_of`)."""

    def __init__(self, handover_s: float = HANDOVER_S):
        self.handover_s = handover_s
        self.who: str | None = None
        self._last = -np.inf

    def offer(self, who: str | None, now: float) -> str | None:
        """None when a sample from ``who`` at ``now`` (s) is from the topic's publisher; else why not."""
        if self._last > -np.inf and who != self.who and now - self._last < self.handover_s:
            return f"two publishers at once ({who or 'unnamed'}, and {self.who or 'unnamed'} before it)"
        if who != self.who:
            self.who = who
        self._last = now
        return None
