"""Modes, tasks and safety rules, end to end: synthetic operator -> recognizer -> machine -> pybullet."""

from pathlib import Path

import numpy as np
import pytest

from gesturefsm.hand.frame import Frame
from gesturefsm.machine.drive import drive
from gesturefsm.machine.behaviour import load_behaviour
from gesturefsm.machine.engine import Engine
from gesturefsm.robot.scene import load_scene
from gesturefsm.scenario.operator import Operator

ROOT = Path(__file__).resolve().parents[1]


def session(scene="all_tasks", behaviour="behaviours/thesis.yaml", script=(), seed=0, skill="default"):
    sc = load_scene(ROOT / "scenes" / f"{scene}.yaml")
    engine = Engine(load_behaviour(ROOT / behaviour, sc), sc)
    op = Operator(list(script), sc, skill, seed)
    return engine, op


def until_done(engine, op, seconds=40.0):
    """Drive until the operator's script is done (and half a second more); every tick."""
    ticks = []
    done_at = [np.inf]

    def stop(tick):
        ticks.append(tick)
        if op.done and done_at[0] == np.inf:
            done_at[0] = tick.t
        return tick.t - done_at[0] > 0.5

    drive(engine, op.frames_until, seconds, op, stop)
    return ticks


def test_interactive_mode_follows_the_hand_and_picks_a_box():
    engine, op = session(script=[{"reach": "box_a"}, {"pose": "grab", "seconds": 0.4}, {"reach": [0.45, -0.2, 0.12]}])
    ticks = until_done(engine, op)
    assert engine.state == "interactive/holding_box"
    assert engine.world.hold.name == "box_a"
    assert engine.world.box_position("box_a")[2] > 0.07  # lifted
    assert any("attached box_a" in n[1] for t in ticks for n in t.notes)
    engine.close()


def test_mode_switch_by_holding_point_and_iterative_swipes():
    engine, op = session(
        script=[
            {"hold": "point", "seconds": 2.4},
            {"pose": "open_hand", "seconds": 0.4},
            {"gesture": "swipe_left"},
            {"wait": 1.5},
        ]
    )
    ticks = until_done(engine, op)
    assert engine.state == "iterative"
    start = next(t.tool for t in ticks if t.state == "iterative")
    end = ticks[-1].tool
    # a swipe to the user's left steps the tool 10 cm along the robot's +y (table workspace)
    np.testing.assert_allclose(end - start, [0, 0.10, 0], atol=0.01)
    engine.close()


def test_playback_mode_plays_the_path():
    engine, op = session(
        script=[
            {"hold": "point", "seconds": 2.4},
            {"pose": "open_hand", "seconds": 0.3},
            {"hold": "point", "seconds": 2.4},
            {"pose": "open_hand", "seconds": 0.3},
            {"pose": "pinch", "seconds": 0.4},
            {"pose": "open_hand", "seconds": 6.0},
        ]
    )
    ticks = until_done(engine, op, 40)
    states = [t.state for t in ticks]
    assert any("playback/player/playing" in s for s in states)
    path = engine.behaviour.paths["demo"]
    visited = np.array([t.tool for t in ticks if "playing" in t.state])
    far = path.points[1]
    assert np.min(np.linalg.norm(visited - far, axis=1)) < 0.01  # went through the path's second point
    engine.close()


def test_live_mode_from_a_behaviour_that_starts_there():
    engine, op = session(
        scene="pick_place", behaviour="examples/behaviours/pinch_and_clutch.yaml", script=[{"reach": [0.5, 0.1, 0.15]}]
    )
    # no left hand: the clutch is open, so the arm must not follow
    ticks = until_done(engine, op, 6)
    assert engine.state == "live/free"
    assert np.linalg.norm(ticks[-1].tool - ticks[0].tool) < 0.005
    engine.close()


def test_a_lost_hand_holds_the_arm_and_it_does_not_jump_back():
    engine, op = session(script=[{"reach": [0.55, 0.0, 0.15]}])
    until_done(engine, op)
    # the hand leaves for 1 s and comes back 10 cm to the right: the arm holds, and
    # following resumes relative to where it is: no jump
    op.perform({"hide": 1.0, "to": [0.10, 0.2, 0.0]})
    before = engine.arm.tool_pose()[0]
    ticks = []
    drive(engine, op.frames_until, 2.0, op, lambda t: ticks.append(t) and False)
    tools = np.array([t.tool for t in ticks])
    assert any(e[1] == "hand_stale" for e in engine.safety_events)
    assert np.max(np.linalg.norm(tools - before, axis=1)) < 0.01
    engine.close()


def test_estop_stops_every_motion_from_any_state_until_reset():
    engine, op = session(script=[{"reach": [0.45, -0.25, 0.12]}])
    drive(engine, op.frames_until, 0.6, op)  # moving now
    engine.estop()
    assert engine.state == "estop"
    ticks = []
    drive(engine, op.frames_until, 2.0, op, lambda t: ticks.append(t) and False)
    speeds = np.linalg.norm(np.diff([t.tool for t in ticks[20:]], axis=0), axis=1) / engine.arm.period
    assert speeds.max() < 0.01  # stopped after braking
    engine.fire("right__grab__onset")
    assert engine.state == "estop"  # nothing else moves it
    engine.reset_estop()
    assert engine.state == "interactive/free"
    engine.close()


def test_a_flickering_grab_shorter_than_the_debounce_does_not_attach():
    engine, op = session(script=[{"reach": "box_a"}])
    drive(engine, op.frames_until, 8.0, op, lambda t: op.done)
    op.script += [{"wait": 0.05}]
    op.perform({"pose": "grab", "hold": 0.04, "blend": 0.02})
    op.perform({"pose": "open_hand", "hold": 0.5, "blend": 0.02})
    drive(engine, op.frames_until, 1.5, op)
    assert engine.world.hold is None and engine.state == "interactive/free"
    engine.close()


def test_low_confidence_frames_are_unknown_and_fire_nothing():
    engine, op = session(script=[{"reach": "box_a"}])
    drive(engine, op.frames_until, 8.0, op, lambda t: op.done)
    # the hand makes a fist (grab) over the box while the tracker is unsure of it
    op.perform({"pose": "grab", "hold": 0.8, "blend": 0.1})
    frames = op.frames_until(engine.t + 0.8)
    assert any(f.label == "grab" for f in frames)
    unsure = engine.behaviour.gestures.min_confidence / 2  # under the gesture file's own threshold
    low = [
        Frame(
            f.timestamp,
            tuple(type(h)(**{**{k: getattr(h, k) for k in h.__slots__}, "confidence": unsure}) for h in f.hands),
            f.id,
        )
        for f in frames
    ]
    for f in low:
        engine.step(f.timestamp, [f])
    assert engine.tops["right"] == "unknown"
    assert engine.world.hold is None and engine.state == "interactive/free"
    engine.close()


def test_random_events_and_dropped_frames_never_leave_the_workspace_or_speed_limit():
    engine, op = session(
        script=[{"reach": [0.6, 0.3, 0.3]}, {"reach": [0.3, -0.4, 0.0]}, {"reach": [0.7, 0.0, 0.4]}],
        skill="novice",
        seed=3,
    )
    rng = np.random.default_rng(0)
    # recognizer and robot events (key commands are tested on their own below)
    triggers = sorted(t for t in engine.behaviour.triggers - {"estop", "reset"} if not t.startswith("key__"))
    ws = engine.ctx.mapping.active
    limit = engine.settings["max_speed"] * engine.arm.period
    tools = [engine.arm.tool_pose()[0]]
    prev_target = engine.ctx.target.copy()
    t = 0.0
    for k in range(1500):
        t += engine.arm.period
        frames = op.frames_until(t)
        if rng.random() < 0.2:
            frames = []  # dropped frames
        for _ in range(rng.poisson(0.3)):
            engine.fire(str(rng.choice(triggers)))  # a burst of random recognizer events
        if not np.array_equal(engine.ctx.target, prev_target):
            # only a hold moves the command between ticks: to where the arm can stop, braking
            assert np.allclose(engine.ctx.target, engine.controller.ik.fk(engine.controller.q_goal)[:3, 3])
            prev_target = engine.ctx.target.copy()
        tick = engine.step(t, frames)
        op.observe(tick.tool, tick.status, engine.ctx.mapping)
        target = engine.ctx.mapping.active.clamp(tick.target)
        assert np.allclose(target, tick.target), "a commanded pose outside the workspace"
        # the commanded position moves at most the speed limit, or back to where the arm can stop
        step = np.linalg.norm(tick.target - prev_target)
        assert step <= limit + 1e-9 or np.linalg.norm(tick.target - tick.tool) < 0.02, "commanded too fast"
        prev_target = tick.target.copy()
        # the tool itself, over 50 ms: within the limit, plus 25% for the servo catching up after lagging
        tools.append(tick.tool)
        if len(tools) > 5:
            assert np.linalg.norm(tools[-1] - tools[-6]) <= 5 * 1.25 * limit, "the tool moved faster than the limit"
    assert ws.contains(engine.arm.tool_pose()[0], margin=0.02)
    engine.close()


def test_playback_scrubbed_by_the_left_hands_grab_while_the_right_hand_stays():
    """Two hands at once: the playback mode's parallel regions."""
    from gesturefsm.hand.synthetic import SyntheticHand, Variability

    engine, op = session(
        script=[
            {"hold": "point", "seconds": 2.4},
            {"pose": "open_hand", "seconds": 0.3},
            {"hold": "point", "seconds": 2.4},
            {"pose": "open_hand", "seconds": 8.0},
        ]
    )
    left = SyntheticHand(
        [
            {"pose": "open_hand", "hold": 6.5},
            {"pose": "grab", "hold": 0.5},
            {"move": [0.12, 0.2, 0.0], "duration": 1.5},
            {"pose": "grab", "hold": 0.5},
            {"pose": "open_hand", "hold": 1.0},
        ],
        Variability(seed=5, side="left", drop_prob=0.0),
    )
    left_frames = list(left)
    k = [0]

    def both(t):
        frames = op.frames_until(t)
        while k[0] + 1 < len(left_frames) and left_frames[k[0] + 1].timestamp <= t:
            k[0] += 1
        lh = left_frames[k[0]].hands
        return [Frame(f.timestamp, f.hands + lh, f.id, label=f.label) for f in frames]

    ticks = []
    # the left hand opens at ~10.6 s (this seed's pace); the grab ends release_s (0.6 s) later
    drive(engine, both, 12.0, op, lambda t: ticks.append(t) and False)
    states = [t.state for t in ticks]
    assert any("playback/timeline/scrubbing" in s for s in states)
    s_max = max(engine.ctx.motion.path_s, 0.0)
    assert s_max > 0.05  # the left hand moved the path index along
    scrubbed = [t.tool for t in ticks if "scrubbing" in t.state]
    assert np.linalg.norm(scrubbed[-1] - scrubbed[0]) > 0.03  # and the arm followed it
    assert "playback/timeline/idle" in ticks[-1].state  # let go: scrubbing ends
    engine.close()


def test_keys_go_through_the_engine_and_scrubbing_is_the_behaviours_transition():
    engine, op = session()
    assert not engine.press("key.scrub_forward")  # interactive mode takes no scrub key
    for _ in range(2):
        assert engine.press("point.hold:2")  # a key standing in for the mode gesture
    assert engine.state.startswith("playback")
    tick = drive(engine, op.frames_until, 0.1, op)
    assert tick.playback.requested == 0.0 and not tick.playback.playing
    assert engine.press("key.scrub_forward")  # behaviours/thesis.yaml: scrub_step(0.05)
    assert engine.ctx.motion.path_s == pytest.approx(0.05 * tick.playback.length)
    assert engine.press("key.scrub_back") and engine.ctx.motion.path_s == 0.0
    engine.estop()
    assert not engine.press("key.scrub_forward")  # an e-stop holds keys as it holds gestures
    with pytest.raises(ValueError, match="key triggers are key.<command>"):
        engine.press("key")
    engine.close()


def test_the_estop_gesture_matches_its_own_name_not_a_suffix(tmp_path):
    from gesturefsm.recognize.events import GestureEvent

    b = tmp_path / "b.yaml"
    b.write_text(
        (ROOT / "behaviours" / "thesis.yaml")
        .read_text()
        .replace("settings:\n", "settings:\n  estop_gesture: thumbs_up\n")
        .replace("../gestures/thesis.yaml", str(ROOT / "gestures" / "thesis.yaml"))
        .replace("../scenes/all_tasks.yaml", str(ROOT / "scenes" / "all_tasks.yaml"))
    )
    sc = load_scene(ROOT / "scenes" / "all_tasks.yaml")
    engine = Engine(load_behaviour(b, sc), sc)
    assert engine.behaviour.estop_gesture.gesture == "thumbs_up"
    engine.debounce = lambda events, tops, t: events  # every event released at once
    fake = [GestureEvent("onset", "thumbs_up", 0.01, side="left")]  # the other hand: not the setting
    engine.step(0.01, [])
    engine.debounce = lambda events, tops, t: fake
    engine.step(0.02, [])
    assert not engine.ctx.estopped
    fake[0] = GestureEvent("onset", "thumbs_up", 0.03)
    engine.step(0.03, [])
    assert engine.ctx.estopped
    engine.close()


def test_a_tick_carries_what_observers_show():
    engine, op = session(script=[{"reach": "box_a"}])
    tick = drive(engine, op.frames_until, 1.0, op)
    assert set(tick.hand) == {"right"} and len(tick.hand["right"]) > 10
    assert tick.ik_ms > 0 and tick.manipulability > 0
    assert tick.playback.path == "demo" and tick.held is None
    assert tick.selected["right"] == tick.tops.get("right", tick.selected["right"])
    engine.close()
