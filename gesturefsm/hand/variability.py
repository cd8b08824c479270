"""How human and how noisy a synthetic performance is: the one knob set a script's
``variability:`` mapping and the synthetic hand both speak."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Variability:
    """How human and how noisy the performance is. ``seed`` makes it repeatable."""

    seed: int = 0
    hand_scale: float | None = None  # None: drawn around 1.0 (sd 0.07)
    speed: float | None = None  # None: drawn around 1.0 (sd 0.12)
    pose_jitter_deg: float = 4.0  # per-joint offset, new for every held pose
    tremor_deg: float = 0.8
    noise_m: float = 0.0015  # sensor noise per joint and axis (sd)
    noise_corr: float = 0.9  # frame-to-frame correlation: the Leap's jitter is slow
    rate_hz: float = 100.0
    timestamp_jitter_s: float = 0.0008
    drop_prob: float = 0.005
    dip_prob: float = 0.002  # chance per frame that a confidence dip starts
    side: str = "right"

    @classmethod
    def perfect(cls, seed: int = 0, **kw) -> "Variability":
        """No noise at all: for tests that need exact geometry."""
        base = dict(
            seed=seed,
            hand_scale=1.0,
            speed=1.0,
            pose_jitter_deg=0.0,
            tremor_deg=0.0,
            noise_m=0.0,
            timestamp_jitter_s=0.0,
            drop_prob=0.0,
            dip_prob=0.0,
        )
        base.update(kw)
        return cls(**base)
