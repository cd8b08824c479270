"""A simulated person operating the robot with the synthetic hand, closed loop.

Like a person watching the arm, the operator moves its hand, looks where the
tool went, and corrects: each ``reach`` is a series of aimed hand movements
(minimum-jerk, with undershoot and aim noise that grow with lower skill) and
reaction pauses, until the tool is within tolerance of the target. Poses and
gestures are the synthetic hand's own, or, with a hand bank (``hands``), a real
person's recorded fingers for every pose the bank has (the rest stay synthetic:
:attr:`Operator.synthetic_poses`). Skill sets noise, speed, hesitation and the
chance of a mistake (a wrong pose flashed for a moment).

Script steps (plain dicts, as in scenario YAML)::

    {reach: box_a}                 # an object's action point (or goal:box_a, or [x, y, z])
    {reach: drawer, socket: 1, pull: 0.15}   # a socket's handle, or pulled out by 0.15 m
    {pose: grab}                   # make a pose and keep it
    {pose: grab, until: held}      # ... and keep showing it until the tool holds something
    {pose: open_hand, until: released, patience: 3}   # ... until it holds nothing (at most 3 s more)
    {gesture: pin}                 # a dynamic gesture
    {hold: point, seconds: 2.2}    # hold a pose (mode switch)
    {wait: 0.5}
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gesturefsm.errors import ConfigError, OptionError
from gesturefsm.hand.poses import POSE_NAMES
from gesturefsm.hand.synthetic import DYNAMIC_NAMES, SyntheticHand, Variability
from gesturefsm.registry import did_you_mean
from gesturefsm.robot.mapping import LEAP_TO_BASE
from gesturefsm.robot.scene import Box, Button, Drawer, Scene


@dataclass(frozen=True)
class Skill:
    """How well a simulated operator moves: aim error and undershoot (fractions), hand speed (m/s),
    reaction pause (s), chances of hesitating and of a wrong pose, hand jitter (m)."""

    aim_sd: float  # relative aim error of a hand movement
    undershoot: float  # mean fraction of the distance a movement falls short
    hand_speed: float  # m/s average hand speed in a movement
    reaction_s: float  # pause to look after a movement
    hesitation: float  # chance of an extra pause before a step
    mistake: float  # chance of flashing a wrong pose before a pose step
    noise_m: float  # sensor-ish jitter of the synthetic hand


SKILLS = {
    "expert": Skill(0.05, 0.05, 0.35, 0.15, 0.02, 0.0, 0.0012),
    "default": Skill(0.10, 0.10, 0.28, 0.22, 0.08, 0.03, 0.0015),
    "novice": Skill(0.20, 0.18, 0.20, 0.35, 0.20, 0.08, 0.0025),
}
STEP_KINDS = ("reach", "pose", "gesture", "hold", "wait")
MAX_STEP_S = 600.0  # s a step may wait or hold: ten minutes, longer than any run's time limit here
# each step field's upper bound (s, or m for lengths): a wait of 1e12 s is a run that never ends
STEP_BOUNDS = {"seconds": MAX_STEP_S, "patience": MAX_STEP_S, "pull": 2.0, "tolerance": 1.0, "above": 1.0}
HAND_HOME = np.array([0.0, 0.20, 0.0])  # palm, Leap frame
HAND_LO = np.array([-0.20, 0.10, -0.15])  # where a seated person comfortably reaches
HAND_HI = np.array([0.20, 0.35, 0.15])
MISTAKES = ("point", "open_hand", "victory")
# what a person watching the arm waits for after a pose: the tool holding something, or not
UNTIL = ("held", "released")
PATIENCE_S = 3.0  # how much longer than ``seconds`` a person keeps a pose the arm does not answer
UNTIL_STEP_S = 0.1  # a pose kept for the arm is extended this much at a time


def poses_needed(script: list[dict]) -> set[str]:
    """Every static pose an operator running ``script`` may show (its start, its steps, its mistakes)."""
    out = {"open_hand"}
    for step in script:
        if "pose" in step:
            out |= {step["pose"], *MISTAKES}
        elif "hold" in step:
            out.add(step["hold"])
    return out


def shown_poses(script: list[dict]) -> set[str]:
    """The poses a script asks the operator to show on purpose (its start, its pose and hold
    steps): what a bank of recorded hands is for."""
    return {"open_hand"} | {s["pose"] for s in script if "pose" in s} | {s["hold"] for s in script if "hold" in s}


def check_bank_covers(bank, script: list[dict], hands: str) -> None:
    """A :class:`ConfigError` (option ``hands``) when ``bank`` holds none of the poses ``script``
    shows: the run would be the synthetic hand's alone, most likely for want of a label map."""
    wanted = shown_poses(script)
    if not any(bank.has(p) for p in wanted):
        raise OptionError(
            "hands",
            f"no recording of {bank.name} in {hands} shows a pose this script shows "
            f"({', '.join(sorted(wanted))}; recorded: {', '.join(bank.poses) or 'none'}): "
            "map the dataset's labels to poses with a label map (hands_labels)",
        )


def bank_for(cfg: dict):
    """The hand bank a scenario's operator config names (``hands``, ``hands_labels``, and
    ``hands_user`` when ``hands`` holds several people: else the first), or None."""
    if not cfg.get("hands"):
        return None
    from gesturefsm.hand.handbank import load_banks

    banks = load_banks(cfg["hands"], cfg.get("hands_labels"))
    user = cfg.get("hands_user")
    if user is None:
        return banks[0]
    for b in banks:
        if b.name == user:
            return b
    raise OptionError(
        "hands_user", f"no person {user!r} in the hands {cfg['hands']} (people: {', '.join(b.name for b in banks)})"
    )


class Operator:
    """Drives a :class:`SyntheticHand` online from a script, watching the tool."""

    def __init__(
        self,
        script: list[dict],
        scene: Scene,
        skill: str = "default",
        seed: int = 0,
        tolerance: float = 0.012,
        where: str = "<operator>",
        bank=None,
    ):
        """``bank``: a :class:`~gesturefsm.hand.handbank.HandBank`: its poses are shown with its recorded fingers."""
        if skill not in SKILLS:
            raise ConfigError(f"unknown skill {skill!r} (known: {', '.join(SKILLS)})", where)
        self.skill = SKILLS[skill]
        self.scene = scene
        self.rng = np.random.default_rng((seed, 7))
        self.tolerance = tolerance
        self.where = where
        self.script = [validate_step(s, scene, where) for s in script]
        self.bank = bank
        self.hand = SyntheticHand(
            [{"pose": "open_hand", "hold": 0.6}], Variability(seed=seed, noise_m=self.skill.noise_m), bank=bank
        )
        # poses shown with the synthetic hand because the bank has none of them
        self.synthetic_poses = sorted(p for p in poses_needed(self.script) if bank is None or not bank.has(p))
        self._frames = iter(self.hand)
        self._next = None
        self.step_i = 0
        self._step_state: dict = {}
        self.tool = None
        self.held = None
        self.mapping = scene.mapping
        self.done = False
        self.started_step_at = 0.0
        self.log: list[tuple[float, str]] = []

    # -- the hand's frames ---------------------------------------------------------------
    def frames_until(self, t: float) -> list:
        """Frames the sensor delivered up to time ``t``; plans more motion when the hand runs out."""
        out = []
        perf = self.hand.performer
        while True:
            if perf.duration - t < 0.05:
                self._plan(t)
            if self._next is None:
                self._next = next(self._frames, None)
                if self._next is None:
                    return out
            if self._next.timestamp > t:
                return out
            out.append(self._next)
            self._next = None

    def observe(self, tool: np.ndarray, status: str, mapping, held=None) -> None:
        """What the operator sees this tick: the tool position (m, base frame), the controller status,
        the mapping and what the tool holds (None: nothing)."""
        self.tool = tool
        self.status = status
        self.mapping = mapping
        self.held = held

    # -- planning ---------------------------------------------------------------------------
    def perform(self, step: dict) -> None:
        """Append one hand step (a synthetic-hand script step: pose, move, hide, rest) to what the
        operator's hand performs next, after what it already plans."""
        from gesturefsm.yamlio import LINE

        # a move the operator plans is the script step's it performs: a bad one is an error at that step's line
        now = self.script[self.step_i] if self.step_i < len(self.script) else {}
        self.hand.performer.add({**step, LINE: now.get(LINE)}, self.where)

    def _plan(self, t: float) -> None:
        """Append hand motion for the current script step (called when the queue is nearly empty)."""
        if self.step_i >= len(self.script):
            self.done = True
            self.perform({"rest": 0.2})
            return
        step = self.script[self.step_i]
        st = self._step_state
        sk = self.skill
        if not st.get("started"):
            st["started"] = True
            self.started_step_at = t
            if self.rng.random() < sk.hesitation:
                self.perform({"rest": float(self.rng.uniform(0.2, 0.6))})
                return
        kind = next(k for k in STEP_KINDS if k in step)
        if kind == "reach":
            if self._reach(step, t):
                self._next_step(t)
        elif kind == "pose":
            if not st.get("shown") and not st.get("mistake") and self.rng.random() < sk.mistake:
                st["mistake"] = True  # a wrong pose flashed for a moment, as people do
                wrong = str(self.rng.choice(MISTAKES))
                self.perform({"pose": wrong, "hold": 0.06, "blend": 0.08})
                return
            if "until" not in step:
                self.perform({"pose": step["pose"], "hold": float(step.get("seconds", 0.4))})
                self._next_step(t)
            elif self._keep_pose(step, t):
                if st.get("shown"):  # keep the hand as it is (a bank's frames of the pose go on in turn)
                    self.perform({"rest": UNTIL_STEP_S})
                else:
                    self.perform({"pose": step["pose"], "hold": float(step.get("seconds", 0.4))})
                st["shown"] = True
            else:
                self._next_step(t)
        elif kind == "hold":
            self.perform({"pose": step["hold"], "hold": float(step.get("seconds", 1.0))})
            self._next_step(t)
        elif kind == "gesture":
            self.perform({"gesture": step["gesture"]})
            self.perform({"rest": 0.3})
            self._next_step(t)
        else:
            self.perform({"rest": float(step["wait"])})
            self._next_step(t)

    def _keep_pose(self, step: dict, t: float) -> bool:
        """True while a pose step with ``until`` should go on: the arm has not answered (the tool
        holds something, or nothing) and the person's patience has not run out."""
        st = self._step_state
        if not st.get("shown"):
            return True
        answered = (self.held is not None) == (step["until"] == "held")
        if answered:
            return False
        waited = t - self.started_step_at - float(step.get("seconds", 0.4))
        patience = float(step.get("patience", PATIENCE_S))
        if waited > patience:
            self.log.append(
                (
                    t,
                    f"step {self.step_i + 1}: gave up after its patience of {patience:g} s: the arm did not "
                    f"answer the {step['pose']} (until: {step['until']})",
                )
            )
            return False
        return True

    def _next_step(self, t: float) -> None:
        self.log.append((t, f"step {self.step_i + 1} done"))
        self.step_i += 1
        self._step_state = {}

    def target_of(self, step: dict) -> np.ndarray:
        """Where a ``reach`` step aims the tool (m, base frame): a position, a pose, a box's goal, or
        an object's action point, a little above it."""
        target = step["reach"]
        s = self.scene.scale  # a scene fitted to a smaller arm: its lengths, and the script's, shrink with it
        if isinstance(target, list):
            return np.array(target, float) * s
        objs = self.scene.objects()
        if target.startswith("goal:"):
            box = objs[target[5:]]
            return box.goal.center + np.array([0, 0, box.size[2] / 2 + 0.01 * s])
        if target in self.scene.poses:
            return self.scene.poses[target]
        obj = objs[target]
        if isinstance(obj, Drawer):
            k = int(step.get("socket", 0))
            return obj.handle_point(k, float(step.get("pull", 0.0)) * s) + np.array([0, 0, 0.008 * s])
        if isinstance(obj, Box):
            return obj.action_point + np.array([0, 0, 0.008 * s])
        return obj.action_point + np.array([0, 0, float(step.get("above", 0.012)) * s])

    def _from_above(self, step: dict) -> bool:
        v = step["reach"]
        return (
            isinstance(v, str) and not v.startswith("goal:") and isinstance(self.scene.objects().get(v), (Box, Button))
        )

    def _reach(self, step: dict, t: float) -> bool:
        """One aimed movement towards the step's target; True when the tool is there."""
        if self.tool is None:
            self.perform({"rest": 0.1})
            return False
        st = self._step_state
        target = self.target_of(step)
        s = self.scene.scale
        if self._from_above(step) and np.linalg.norm((target - self.tool)[:2]) > 0.015 * s:
            target = target + np.array([0, 0, 0.05 * s])  # come from above, as one would over a box
        err = target - self.tool
        tol = float(step.get("tolerance", self.tolerance)) * s
        obj = self.scene.objects().get(step["reach"]) if isinstance(step["reach"], str) else None
        if obj is not None and "tolerance" not in step:
            tol = min(tol, 0.4 * obj.zone)  # aim well inside the object's action zone
        if step.get("along") is not None:  # strict axis: only the error along it matters
            a = np.asarray(step["along"], float)
            err = a * (err @ a)
        if np.linalg.norm(err) <= tol:
            return True
        st["moves"] = st.get("moves", 0) + 1
        if st["moves"] > 40:
            self.log.append((t, f"step {self.step_i + 1}: gave up reaching"))
            return True
        sk = self.skill
        gain = 1.0 - abs(self.rng.normal(sk.undershoot, sk.undershoot / 2))
        noise = self.rng.normal(0, sk.aim_sd * np.linalg.norm(err), 3)
        want = err * gain + noise
        A = self.mapping.scale * (self.mapping.active.matrix @ LEAP_TO_BASE)
        d_hand = np.linalg.solve(A, want)
        palm = self.hand.performer.key.palm
        dest = np.clip(palm + d_hand, HAND_LO, HAND_HI)
        if np.linalg.norm(dest - palm) < 0.01 and np.linalg.norm(d_hand) > 0.01:
            # at the edge of comfortable reach: take the hand out of view, bring it back to
            # the middle, and go on from there (relative mapping re-anchors: the arm waits)
            self.perform({"hide": 0.35, "to": [float(v) for v in HAND_HOME]})
            self.perform({"rest": 0.25})
            return False
        dist = float(np.linalg.norm(dest - palm))
        self.perform({"move": [float(v) for v in dest], "duration": 0.15 + dist / sk.hand_speed})
        # look: wait for the arm to catch up (its speed is limited) before correcting
        lag = float(np.linalg.norm(want)) / 0.25
        self.perform({"rest": sk.reaction_s + lag})
        return False


def validate_step(step, scene: Scene, where: str) -> dict:
    """``step`` checked against the scene (objects, poses, gestures, numbers); returns it. A bad
    step is a :class:`ConfigError` at ``where`` and its line."""
    from gesturefsm.yamlio import LINE, Doc

    line = step.get(LINE) if isinstance(step, dict) else None
    if not isinstance(step, dict):
        raise ConfigError("an operator step is a mapping like {reach: box_a}", where, line)
    kinds = [k for k in STEP_KINDS if k in step]
    if len(kinds) != 1:
        raise ConfigError(f"an operator step needs exactly one of {', '.join(STEP_KINDS)}", where, line)
    kind = kinds[0]
    allowed = {
        "reach": {"socket", "pull", "tolerance", "along", "above"},
        "pose": {"seconds", "until", "patience"},
        "hold": {"seconds"},
        "gesture": set(),
        "wait": set(),
    }[kind]
    Doc(step, where, f"{kind} step", line).check_keys([kind, *sorted(allowed)])  # an unknown one at its own line
    v = step[kind]
    objs = scene.objects()
    if kind == "reach":
        if isinstance(v, list):
            if len(v) != 3 or not all(isinstance(a, (int, float)) for a in v):
                raise ConfigError(f"reach needs an object, a pose, goal:BOX or [x, y, z], got {v!r}", where, line)
        elif not isinstance(v, str):
            raise ConfigError(f"reach needs an object, a pose, goal:BOX or [x, y, z], got {v!r}", where, line)
        elif v.startswith("goal:"):
            if v[5:] not in objs or not isinstance(objs[v[5:]], Box) or objs[v[5:]].goal is None:
                raise ConfigError(f"reach {v!r}: no box {v[5:]!r} with a goal in the scene", where, line)
        elif v not in objs and v not in scene.poses:
            raise ConfigError(
                f"reach {v!r}: not an object or pose of the scene "
                f"(objects: {', '.join(objs) or 'none'}; poses: {', '.join(scene.poses) or 'none'})",
                where,
                line,
            )
        if "socket" in step:
            if not isinstance(objs.get(v), Drawer) or not (0 <= int(step["socket"]) < objs[v].sockets):
                raise ConfigError(f"reach {v!r}: socket {step['socket']!r} is not a socket of a drawer", where, line)
    elif kind in ("pose", "hold"):
        if v not in POSE_NAMES:
            raise ConfigError(f"unknown pose {v!r} (known: {', '.join(POSE_NAMES)})", where, line)
        if "until" in step and step["until"] not in UNTIL:
            raise ConfigError(
                f"pose.until must be {' or '.join(UNTIL)}, got {step['until']!r}"
                f"{did_you_mean(str(step['until']), UNTIL)}",
                where,
                line,
            )
    elif kind == "gesture":
        if v not in DYNAMIC_NAMES:
            raise ConfigError(f"unknown gesture {v!r} (known: {', '.join(DYNAMIC_NAMES)})", where, line)
    else:
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not 0 <= v <= MAX_STEP_S:
            raise ConfigError(f"wait needs seconds in [0, {MAX_STEP_S:g}], got {v!r}", where, line)
    for k, hi in STEP_BOUNDS.items():
        if k in step and (not isinstance(step[k], (int, float)) or isinstance(step[k], bool) or not 0 <= step[k] <= hi):
            raise ConfigError(f"{kind}.{k} must be a number in [0, {hi:g}], got {step[k]!r}", where, line)
    return step
