"""The synthetic hand: a seeded, imperfect person performing a script in front of a Leap.

A script is a list of steps (plain dicts, as in YAML)::

    - {pose: grab, hold: 1.0}             # blend to a pose, then hold it (label: grab)
    - {move: [0.05, 0.25, 0.0], duration: 0.8}   # palm to a point, sensor frame, m
    - {gesture: swipe_left}               # a dynamic gesture (label: swipe_left)
    - {hide: 0.5}                         # hand out of view
    - {rest: 0.5}                         # keep the current pose, label none

Every frame carries its ground-truth ``label``: the pose while it is held (not
while blending into it), the dynamic gesture while it moves, else ``None``.
Human variability comes from :class:`Variability`: hand size, speed, pose jitter,
tremor, sensor noise, ~100 Hz with timestamp jitter, dropped frames, confidence dips.

With a :class:`~gesturefsm.hand.handbank.HandBank` the hand shows the poses the bank
has with a real person's recorded fingers (and their tracking confidence), carried
on the synthetic palm's position, orientation and motion; other poses and the
dynamic gestures' finger motion stay synthetic.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from collections.abc import Callable, Iterator

import numpy as np

from gesturefsm.errors import ConfigError
from gesturefsm.hand.frame import DIRECTIONS, Frame, Hand
from gesturefsm.hand.handmodel import _ELBOW, _WRIST, HandGeometry, hand_axes, skeleton_local, to_sensor
from gesturefsm.hand.poses import POSE_NAMES, pose
from gesturefsm.hand.source import SourceBase, SourceSpec
from gesturefsm.hand.variability import Variability
from gesturefsm.yamlio import LINE, Doc

HOME = np.array([0.0, 0.20, 0.0])  # a comfortable palm position 20 cm above the sensor

SWIPES = {f"swipe_{name}": d for name, d in DIRECTIONS.items()}
DYNAMIC_NAMES = tuple(SWIPES) + ("touch", "pin", "circle_cw", "circle_ccw")
STEP_KINDS = ("pose", "move", "gesture", "hide", "rest")
_STEP_OPTIONS = {
    "pose": ("hold", "blend"),
    "move": ("duration",),
    "gesture": ("still", "distance"),
    "hide": ("to",),
    "rest": (),
}


@dataclass
class _Key:
    """The hand's target state at the end of a segment."""

    params: np.ndarray
    palm: np.ndarray
    direction: np.ndarray
    normal: np.ndarray
    real: str | None = None  # the bank pose whose recorded fingers are shown, else synthetic


@dataclass
class Segment:
    """One timed part of a performance: duration (s), label, whether the hand is visible, its state
    over the part's phase, and recorded fingers to show instead (or None)."""

    duration: float
    label: str | None
    visible: bool
    # state(s in [0, 1]) -> (params, palm, direction, normal)
    state: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = field(repr=False)
    # real(s, t) -> (local joints, confidence): recorded fingers in place of the params, or None
    real: Callable[[float, float], tuple[np.ndarray, float]] | None = field(default=None, repr=False)


def _error(where: tuple, message: str) -> ConfigError:
    file, line, step = where
    return ConfigError(message if line else f"step {step}: {message}", file, line)


def _smooth(s: float) -> float:
    return s * s * (3 - 2 * s)


def _min_jerk(s: float) -> float:
    return s**3 * (10 - 15 * s + 6 * s * s)


def _mirror(v, side: str) -> np.ndarray:
    v = np.array(v, dtype=float)
    if side == "left":
        v[0] = -v[0]
    return v


class Performer:
    """Turns a script into timed segments for one seeded person."""

    def __init__(self, script: list[dict], var: Variability, source_name: str = "<script>", bank=None):
        self.var = var
        self.bank = bank
        self.rng = np.random.default_rng(var.seed)
        rng = self.rng
        self.scale = var.hand_scale if var.hand_scale is not None else float(np.clip(rng.normal(1, 0.07), 0.85, 1.15))
        self.speed = var.speed if var.speed is not None else float(np.clip(rng.normal(1, 0.12), 0.7, 1.4))
        self.geom = HandGeometry(self.scale)
        self.phase = float(rng.uniform(0, 1000)) if bank is not None else 0.0  # where in the bank's frames
        start = pose("open_hand", self.scale)
        self.key = _Key(
            start.params.copy(),
            HOME.copy(),
            _mirror(start.direction, var.side),
            _mirror(start.normal, var.side),
            self._real("open_hand"),
        )
        self.segments: list[Segment] = []
        for i, step in enumerate(script):
            line = step.get(LINE) if isinstance(step, dict) else None
            self._compile(step, (source_name, line, i + 1))

    # -- compiling steps --------------------------------------------------------
    def add(self, step: dict, source: str = "<live>") -> None:
        """Append one more step while the hand performs (a closed-loop operator's next move)."""
        self._compile(step, (source, step.get(LINE), len(self.segments) + 1))

    def _compile(self, step: dict, where: tuple) -> None:
        if not isinstance(step, dict):
            raise _error(where, "a step must be a mapping like {pose: grab}")
        kinds = [k for k in STEP_KINDS if k in step]
        if len(kinds) != 1:
            raise _error(where, f"a step needs exactly one of {', '.join(STEP_KINDS)}")
        kind = kinds[0]
        file, line, n = where
        # an unknown option is an error at its own line, with the closest known one
        Doc(step, file, f"{kind} step" if line else f"step {n}: {kind} step", line).check_keys(
            [kind, *_STEP_OPTIONS[kind]]
        )
        getattr(self, f"_step_{kind}")(step, where)

    def _num(self, step: dict, key: str, default: float, where: str) -> float:
        v = step.get(key, default)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not np.isfinite(v) or v < 0:
            raise _error(where, f"{key} must be a non-negative number, got {v!r}")
        return float(v)

    def _real(self, name: str | None) -> str | None:
        return name if self.bank is not None and name is not None and self.bank.has(name) else None

    def _shown(self, key: _Key, t: float) -> tuple[np.ndarray, float | None]:
        """Local joints of ``key``'s fingers at time ``t``: recorded (with their confidence) or synthetic."""
        if key.real is not None:
            return self.bank.at(key.real, t, self.phase)
        return skeleton_local(key.params, self.geom), None

    def _blend_to(self, params, palm, direction, normal, duration, label=None, real=None):
        a = self.key
        b = _Key(params, palm, direction, normal, real)

        def state(s, a=a, b=b):
            k = _smooth(s)
            return (
                (1 - k) * a.params + k * b.params,
                (1 - k) * a.palm + k * b.palm,
                (1 - k) * a.direction + k * b.direction,
                (1 - k) * a.normal + k * b.normal,
            )

        fingers = None
        if a.real is not None or b.real is not None:

            def fingers(s, t, a=a, b=b):  # from one hand to the other, real or synthetic
                (la, ca), (lb, cb) = self._shown(a, t), self._shown(b, t)
                k = _smooth(s)
                conf = cb if ca is None else ca if cb is None else (1 - k) * ca + k * cb
                return (1 - k) * la + k * lb, conf

        self.segments.append(Segment(duration, label, True, state, fingers))
        self.key = b

    def _hold(self, duration, label, visible=True):
        k = self.key
        params = k.params
        if label and self.var.pose_jitter_deg and k.real is None:
            params = params + self.rng.normal(0, self.var.pose_jitter_deg, k.params.shape)
            if label in POSE_NAMES:
                params = pose(label, self.scale).settle(params, self.geom)
        fingers = None if k.real is None else (lambda s, t, k=k: self._shown(k, t))
        self.segments.append(
            Segment(duration, label, visible, lambda s, p=params, k=k: (p, k.palm, k.direction, k.normal), fingers)
        )

    def _step_pose(self, step, where):
        name = step["pose"]
        if name not in POSE_NAMES:
            raise _error(where, f"unknown pose {name!r} (known: {', '.join(POSE_NAMES)})")
        p = pose(name, self.scale)
        blend = self._num(step, "blend", 0.3, where) / self.speed
        hold = self._num(step, "hold", 1.0, where)
        side = self.var.side
        self._blend_to(
            p.params.copy(),
            self.key.palm,
            _mirror(p.direction, side),
            _mirror(p.normal, side),
            blend,
            real=self._real(name),
        )
        self._hold(hold, name)

    def _step_move(self, step, where):
        target = step["move"]
        if not (
            isinstance(target, (list, tuple)) and len(target) == 3 and all(isinstance(v, (int, float)) for v in target)
        ):
            raise _error(where, f"move needs [x, y, z] in metres, got {target!r}")
        duration = self._num(step, "duration", 0.8, where) / self.speed
        k = self.key
        self._blend_to(k.params, np.array(target, float), k.direction, k.normal, duration, real=k.real)

    def _step_hide(self, step, where):
        """Out of view for a while; with ``to: [x, y, z]`` the hand comes back there (a person
        re-centring the hand; relative mapping re-anchors, so the arm does not move)."""
        self._hold(self._num(step, "hide", 0.5, where), None, visible=False)
        if "to" in step:
            to = step["to"]
            if not (isinstance(to, (list, tuple)) and len(to) == 3 and all(isinstance(v, (int, float)) for v in to)):
                raise _error(where, f"hide.to needs [x, y, z] in metres, got {to!r}")
            k = self.key
            self.key = _Key(k.params, np.array(to, float), k.direction, k.normal, k.real)

    def _step_rest(self, step, where):
        self._hold(self._num(step, "rest", 0.5, where), None)

    def _step_gesture(self, step, where):
        name = step["gesture"]
        if name not in DYNAMIC_NAMES:
            raise _error(where, f"unknown gesture {name!r} (known: {', '.join(DYNAMIC_NAMES)})")
        still = self._num(step, "still", 0.35, where)
        sp = self.speed * float(np.clip(self.rng.normal(1, 0.08), 0.8, 1.25))
        if name in SWIPES:
            self._with_pose("open_hand", where)
            self._hold(still, None)
            dist = float(step.get("distance", 0.2)) * self.scale
            axis = _mirror(SWIPES[name], "right")
            self._path(0.42 / sp, name, lambda s: axis * dist * _min_jerk(s))
            self._hold(still, None)
        elif name in ("circle_cw", "circle_ccw"):
            self._with_pose("point", where)
            self._hold(still, None)
            r = 0.06 * self.scale
            sign = -1.0 if name == "circle_cw" else 1.0  # cw as the user sees it (x right, y up)

            def off(s):
                th = np.pi / 2 + sign * 2 * np.pi * _smooth(s)
                return np.array([r * np.cos(th), r * np.sin(th) - r, 0.0])

            self._path(1.0 / sp, name, off)
            self._hold(still, None)
        elif name == "touch":
            self._with_pose("point", where)
            self._hold(still, None)
            depth = 0.05 * self.scale

            def off(s):  # push towards the screen, stop, pull back
                if s < 0.4:
                    k = _min_jerk(s / 0.4)
                elif s < 0.6:
                    k = 1.0
                else:
                    k = 1.0 - _min_jerk((s - 0.6) / 0.4)
                return np.array([0.0, 0.0, -depth * k])

            self._path(0.6 / sp, name, off)
            self._hold(still, None)
        else:  # pin: palm still, the index taps down like a piano key
            self._with_pose("point", where)
            self._hold(still, None)
            k = self.key

            def state(s, k=k):
                p = k.params.copy()
                p[1, 1] += 50.0 * np.sin(np.pi * s)
                return p, k.palm, k.direction, k.normal

            self.segments.append(Segment(0.32 / sp, name, True, state))
            self._hold(still, None)

    def _with_pose(self, name, where):
        """The pose a dynamic gesture is made with: synthetic fingers (the gesture moves them)."""
        p = pose(name, self.scale)
        if self.key.real is not None or not np.allclose(self.key.params, p.params):
            side = self.var.side
            self._blend_to(
                p.params.copy(), self.key.palm, _mirror(p.direction, side), _mirror(p.normal, side), 0.3 / self.speed
            )

    def _path(self, duration, label, offset):
        k = self.key

        def state(s, k=k):
            return k.params, k.palm + offset(s), k.direction, k.normal

        self.segments.append(Segment(duration, label, True, state))
        self.key = _Key(k.params, k.palm + offset(1.0), k.direction, k.normal, k.real)

    @property
    def duration(self) -> float:
        """The whole performance's length (s)."""
        return sum(s.duration for s in self.segments)


class SyntheticHand(SourceBase):
    """A :class:`Performer` sampled like a Leap: ~100 Hz, noisy, sometimes dropping frames."""

    def __init__(
        self,
        script: list[dict] | None = None,
        variability: Variability | None = None,
        name: str = "<script>",
        bank=None,
    ):
        """``bank``: a :class:`~gesturefsm.hand.handbank.HandBank` whose recorded fingers show its poses."""
        self.var = variability or Variability()
        self.script = script if script is not None else default_script()
        self.performer = Performer(self.script, self.var, name, bank)
        self.rate_hz = self.var.rate_hz

    @property
    def duration(self) -> float:
        """The whole performance's length (s)."""
        return self.performer.duration

    def __iter__(self) -> Iterator[Frame]:
        var, perf = self.var, self.performer
        rng = np.random.default_rng((var.seed, 1))
        geom = perf.geom
        dt = 1.0 / var.rate_hz
        tremor_phase = rng.uniform(0, 2 * np.pi, (5, 4))
        t_seg, seg_i, t = 0.0, 0, 0.0
        frame_id, dip_left = 0, 0
        prev_palm = None
        noise = None
        hand_id = 1
        while seg_i < len(perf.segments):
            seg = perf.segments[seg_i]
            if t - t_seg >= seg.duration:
                t_seg += seg.duration
                seg_i += 1
                continue
            s = (t - t_seg) / seg.duration if seg.duration > 0 else 1.0
            params, palm, direction, normal = seg.state(s)
            stamp = t + (rng.normal(0, var.timestamp_jitter_s) if var.timestamp_jitter_s else 0.0)
            t += dt
            frame_id += 1
            if var.drop_prob and rng.random() < var.drop_prob:
                continue
            if not seg.visible:
                prev_palm = None
                hand_id += 1  # the Leap gives a returning hand a new id
                yield Frame(stamp, (), frame_id, label=None)
                continue
            if var.tremor_deg:
                params = params + var.tremor_deg * np.sin(2 * np.pi * 8.0 * t + tremor_phase)
            axes = hand_axes(direction, normal, var.side)
            real_conf = None
            if seg.real is not None:
                local, real_conf = seg.real(s, stamp)
            else:
                local = skeleton_local(params, geom)
            joints = to_sensor(local, palm, axes)
            if var.noise_m:
                # AR(1) jitter with the given sd and frame-to-frame correlation
                rho = var.noise_corr
                fresh = rng.normal(0, var.noise_m * np.sqrt(1 - rho * rho), (26, 3))
                noise = fresh if noise is None else rho * noise + fresh
                if real_conf is None:  # recorded fingers carry their tracker's own noise
                    joints = joints + noise[:25].reshape(5, 5, 3)
                palm_seen = palm + noise[25] / 2
            else:
                palm_seen = palm.copy()
            vel = np.zeros(3) if prev_palm is None else (palm - prev_palm) / dt
            prev_palm = palm
            if dip_left == 0 and var.dip_prob and rng.random() < var.dip_prob:
                dip_left = int(rng.integers(5, 16))
            if real_conf is not None:
                conf = float(real_conf)  # the tracker's confidence in that recorded hand
            elif dip_left:
                dip_left -= 1
                conf = float(rng.uniform(0.15, 0.35))
            else:
                conf = min(1.0, max(0.0, float(rng.normal(0.97, 0.02))))
            wrist = to_sensor(_WRIST * geom.scale, palm, axes)
            elbow = to_sensor(_ELBOW * geom.scale, palm, axes)
            hand = Hand(
                hand_id, var.side, conf, palm_seen, axes[:, 2].copy(), axes[:, 0].copy(), joints, vel, wrist, elbow
            )
            yield Frame(stamp, (hand,), frame_id, label=seg.label)


def default_script(reps: int = 1) -> list[dict]:
    """Every shipped static pose and dynamic gesture, ``reps`` times, with rests between."""
    steps: list[dict] = []
    for _ in range(reps):
        for name in POSE_NAMES:
            steps += [{"pose": name, "hold": 1.0}, {"pose": "open_hand", "hold": 0.3}]
        for name in DYNAMIC_NAMES:
            steps += [{"gesture": name}, {"rest": 0.3}]
    return steps


def wander_script(
    seed: int,
    seconds: float = 60.0,
    poses: tuple[str, ...] = ("open_hand", "grab", "point", "pinch", "victory", "rock", "thumbs_up"),
) -> list[dict]:
    """Ordinary hand motion that is no dynamic gesture: unhurried moves about the
    workspace, pose changes and pauses. For measuring false fires."""
    rng = np.random.default_rng(seed)
    steps: list[dict] = []
    total = 0.0
    while total < seconds:
        r = rng.random()
        if r < 0.45:
            target = HOME + rng.uniform([-0.12, -0.08, -0.08], [0.12, 0.10, 0.08])
            d = float(rng.uniform(0.8, 1.6))
            steps.append({"move": [round(float(v), 4) for v in target], "duration": d})
        elif r < 0.8:
            d = float(rng.uniform(0.5, 1.5))
            steps.append({"pose": str(rng.choice(poses)), "hold": d})
            d += 0.3
        else:
            d = float(rng.uniform(0.3, 1.0))
            steps.append({"rest": d})
        total += d
    return steps


def mixed_script(
    seed: int, gestures: int = 40, names: tuple[str, ...] = DYNAMIC_NAMES, idle_s: tuple[float, float] = (4.0, 8.0)
) -> list[dict]:
    """Ordinary motion (:func:`wander_script`) with a dynamic gesture after every stretch:
    for measuring spotting in a continuous stream."""
    rng = np.random.default_rng((seed, 2))
    steps: list[dict] = []
    for i in range(gestures):
        steps += wander_script(seed * 1000 + i, seconds=float(rng.uniform(*idle_s)))
        steps.append({"gesture": str(rng.choice(names))})
    return steps


def open_synthetic(spec: SourceSpec) -> SyntheticHand:
    """The synthetic hand of ``spec.script`` (every shipped gesture without one), seeded by ``spec.seed``."""
    if spec.script:
        from gesturefsm.hand.scripts import load_script

        steps, var = load_script(spec.script)
        return SyntheticHand(steps, Variability(**{"seed": spec.seed, **var}), spec.script)
    return SyntheticHand(variability=Variability(seed=spec.seed))
