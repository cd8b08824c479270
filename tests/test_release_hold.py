"""A gesture's end must last release_s before the machine sees it: one bad frame does not drop a box.

The Debouncer is fed what a recognizer says tick by tick; the engine tests drive the
whole loop with the synthetic operator.
"""

from pathlib import Path

import numpy as np
import pytest

from gesturefsm.errors import ConfigError
from gesturefsm.machine.behaviour import load_behaviour, parse_behaviour
from gesturefsm.machine.engine import Engine
from gesturefsm.machine.safety import Debouncer
from gesturefsm.recognize.events import EventTracker
from gesturefsm.robot.scene import load_scene
from gesturefsm.scenario.operator import Operator
from gesturefsm.machine.drive import drive
from gesturefsm.yamlio import load_yaml

ROOT = Path(__file__).resolve().parents[1]
TICK = 0.01


def machine_sees(tops: list[str], release_s: float, offsets=None, urgent=frozenset()) -> list[str]:
    """What reaches the machine when the recognizer selects ``tops[i]`` at tick i (10 ms apart)."""
    tracker, deb = EventTracker("right"), Debouncer(0.1, release_s, offsets, urgent)
    seen = []
    for i, top in enumerate(tops):
        t = (i + 1) * TICK
        for e in deb(tracker.update(top, t), {"right": top}, t):
            if e.kind != "hold":
                seen.append(f"{e.gesture}.{e.kind}@{round(t / TICK)}")
    return seen


def test_one_frame_of_none_in_a_held_fist_is_not_a_release():
    fist = ["grab"] * 30 + ["none"] * 5 + ["grab"] * 30  # 50 ms read as none mid-carry
    assert machine_sees(fist, release_s=0.3) == ["grab.onset@11"]
    # without the hold the box would be let go and taken again
    assert machine_sees(fist, release_s=0.0) == ["grab.onset@11", "grab.offset@31", "none.onset@31", "grab.onset@46"]


def test_a_real_release_ends_the_gesture_after_release_s_and_none_follows_in_order():
    seen = machine_sees(["grab"] * 30 + ["none"] * 50, release_s=0.3)
    assert seen == ["grab.onset@11", "grab.offset@61", "none.onset@61"]


def test_another_gesture_waits_for_the_held_ones_offset_and_comes_after_it():
    # a fist read as point for 0.15 s mid-carry is not a release either
    assert machine_sees(["grab"] * 30 + ["point"] * 15 + ["grab"] * 30, release_s=0.3) == ["grab.onset@11"]
    # grab -> open_hand: the box is let go release_s after the fist went, and open_hand counts then
    assert machine_sees(["grab"] * 30 + ["none"] * 3 + ["open_hand"] * 40, release_s=0.3) == [
        "grab.onset@11",
        "grab.offset@61",
        "none.onset@61",
        "open_hand.onset@61",
    ]
    assert machine_sees(["grab"] * 30 + ["open_hand"] * 40, release_s=0.3) == [
        "grab.onset@11",
        "grab.offset@61",
        "open_hand.onset@61",
    ]


def test_only_offsets_the_behaviour_listens_to_are_held_back():
    tops = ["open_hand"] * 30 + ["none"] * 30
    assert machine_sees(tops, 0.3, offsets={("right", "grab")}) == [
        "open_hand.onset@11",
        "open_hand.offset@31",
        "none.onset@31",
    ]


def test_losing_the_hand_while_a_release_is_pending_keeps_holding_until_it_is_back():
    tops = ["grab"] * 30 + ["none"] * 5 + ["no_hand"] * 40 + ["grab"] * 20
    assert machine_sees(tops, release_s=0.3) == ["grab.onset@11", "no_hand.onset@36"]
    # back with an open hand instead: the grab ends release_s later, as any offset
    tops = ["grab"] * 30 + ["none"] * 5 + ["no_hand"] * 40 + ["open_hand"] * 40
    assert machine_sees(tops, release_s=0.3) == [
        "grab.onset@11",
        "no_hand.onset@36",
        "grab.offset@106",
        "open_hand.onset@106",
    ]


def test_the_estop_gesture_is_not_delayed_by_a_pending_release():
    tops = ["grab"] * 30 + ["none"] * 2 + ["rock"] * 30
    without = machine_sees(tops, release_s=0.0)
    assert without[-1].startswith("rock.onset@")
    with_hold = machine_sees(tops, release_s=1.0, urgent={(None, "rock")})
    assert with_hold[-1] == without[-1] and with_hold[-3].startswith("grab.offset@")  # the same tick, in order
    # not urgent, it would wait the whole second
    assert machine_sees(tops, release_s=1.0)[-1] != without[-1]


def session(release_s=None, script=()):
    sc = load_scene(ROOT / "scenes" / "all_tasks.yaml")
    b = load_behaviour(ROOT / "behaviours" / "thesis.yaml", sc)
    if release_s is not None:
        b.settings["release_s"] = release_s
    engine = Engine(b, sc)
    return engine, Operator(list(script), sc, "default", 0)


def carrying(release_s=None):
    """An engine whose operator holds box_a, lifted."""
    engine, op = session(
        release_s, [{"reach": "box_a"}, {"pose": "grab", "seconds": 0.4}, {"reach": [0.45, -0.2, 0.14]}]
    )
    drive(engine, op.frames_until, 30.0, op, lambda t: op.done)
    assert engine.state == "interactive/holding_box"
    return engine, op


def flicker(op, seconds):
    """The fist is read as something else for ``seconds``, then is a fist again."""
    op.perform({"pose": "three", "hold": seconds, "blend": 0.01})
    op.perform({"pose": "grab", "hold": 1.0, "blend": 0.01})


def test_the_thesis_behaviour_keeps_a_box_through_a_short_misread_and_the_arm_waits_meanwhile():
    engine, op = carrying()
    assert engine.settings["release_s"] == 0.6
    flicker(op, 0.08)
    ticks = []
    drive(engine, op.frames_until, 1.2, op, lambda t: ticks.append(t) and False)
    assert engine.world.hold is not None and engine.world.hold.name == "box_a"
    assert all(t.state == "interactive/holding_box" for t in ticks)
    engine.close()
    engine, op = carrying(release_s=0.0)  # as before: let go, taken again
    flicker(op, 0.08)
    ticks = []
    drive(engine, op.frames_until, 1.2, op, lambda t: ticks.append(t) and False)
    assert "interactive/free" in {t.state for t in ticks}
    engine.close()


def test_while_a_release_is_pending_the_arm_does_not_move_with_the_hand():
    engine, op = carrying()
    # the hand opens (read as none, not open_hand) and moves on at once: the box stays where it was let go
    op.perform({"pose": "three", "hold": 0.02, "blend": 0.01})
    op.perform({"move": [0.10, 0.25, 0.05], "duration": 0.6})
    ticks = []
    drive(engine, op.frames_until, 1.5, op, lambda t: ticks.append(t) and False)
    pending = [t for t in ticks if t.state == "interactive/holding_box" and t.tops.get("right") != "grab"]
    assert pending, "the release was never pending"
    tools = np.array([t.tool for t in pending])
    assert np.max(np.linalg.norm(tools - tools[0], axis=1)) < 0.003  # braking only, no new motion
    assert engine.state == "interactive/free" and engine.world.hold is None
    engine.close()


def test_estop_during_a_pending_release_stops_at_once():
    engine, op = carrying()
    op.perform({"pose": "three", "hold": 1.0, "blend": 0.01})
    drive(engine, op.frames_until, 2.0, op, lambda t: engine.debounce.releasing)
    assert engine.debounce.releasing and engine.state == "interactive/holding_box"
    engine.estop()
    assert engine.state == "estop" and engine.ctx.estopped
    engine.close()


def test_release_s_is_a_behaviour_setting_checked_like_the_others():
    data = load_yaml(ROOT / "behaviours" / "thesis.yaml")
    data["settings"]["release_s"] = -1
    with pytest.raises(ConfigError, match="release_s"):
        parse_behaviour(data, str(ROOT / "behaviours" / "thesis.yaml"))
