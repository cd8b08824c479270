"""The controller keeps the tool speed and the workspace box on every commanded step."""

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gesturefsm.machine.behaviour import load_behaviour
from gesturefsm.machine.context import switch_workspace
from gesturefsm.machine.engine import Engine
from gesturefsm.robot.controller import BOX_TOL_M, TRANSIT_SLACK_M, Controller
from gesturefsm.robot.mapping import Workspace
from gesturefsm.robot.scene import load_scene
from gesturefsm.robot.sim import Simulation

ROOT = Path(__file__).resolve().parents[1]
DOWN = np.array([1.0, 0.0, 0.0, 0.0])
SPEED = 0.25


def allowed(out: float, envelope: float) -> float:
    """The contract: inside (to IK accuracy) stays inside; outside never strays far from the closest approach."""
    return BOX_TOL_M if out <= BOX_TOL_M else min(envelope, max(out, BOX_TOL_M) + TRANSIT_SLACK_M)


def out_of(p: np.ndarray, ws: Workspace) -> float:
    """How far (Chebyshev, m) ``p`` lies outside the box; 0 inside."""
    lo, hi = ws.box_start, ws.box_start + ws.box_size
    return float(np.max(np.maximum(np.maximum(lo - p, p - hi), 0.0)))


@pytest.fixture(scope="module")
def world():
    sim = Simulation(load_scene(ROOT / "scenes" / "all_tasks.yaml"))
    yield sim
    sim.close()


corner = st.tuples(st.floats(0.2, 0.6), st.floats(-0.5, 0.3), st.floats(0.0, 0.5))
size = st.tuples(st.floats(0.02, 0.5), st.floats(0.02, 0.6), st.floats(0.02, 0.5))
goal = st.tuples(st.floats(-1.0, 1.2), st.floats(-1.0, 1.0), st.floats(-0.3, 1.2))


@settings(
    max_examples=int(os.environ.get("GESTUREFSM_FUZZ_EXAMPLES", 12)),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    boxes=st.lists(st.tuples(corner, size), min_size=2, max_size=3),
    goals=st.lists(goal, min_size=3, max_size=5),
    seed=st.integers(0, 2**16),
)
def test_random_goals_in_random_workspaces_keep_tool_speed_and_box_every_tick(world, boxes, goals, seed):
    sim = world
    sim.reset()
    ctl = Controller(sim, max_tool_speed=SPEED)
    rng = np.random.default_rng(seed)
    spaces = [
        Workspace(f"w{k}", np.eye(3), np.zeros(3), np.array(b, float), np.array(s, float), DOWN)
        for k, (b, s) in enumerate(boxes)
    ]
    ctl.workspace = spaces[0]
    p_prev = ctl.ik.fk(ctl.q_cmd)[:3, 3]
    envelope = allowed(out_of(p_prev, ctl.workspace), np.inf)
    for g in goals:
        if rng.random() < 0.5:  # a workspace switch, often mid-motion
            ctl.workspace = spaces[int(rng.integers(len(spaces)))]
            envelope = allowed(out_of(p_prev, ctl.workspace), np.inf)
        ctl.set_goal(np.array(g), DOWN if rng.random() < 0.7 else None)
        assert out_of(ctl.goal_pos, ctl.workspace) < 1e-9 or ctl.status.status == "unreachable"
        for _ in range(int(rng.integers(5, 60))):
            ctl.tick()
            p = ctl.ik.fk(ctl.q_cmd)[:3, 3]
            assert np.linalg.norm(p - p_prev) <= SPEED * sim.period * (1 + 1e-6), "the tool outran max_speed"
            out = out_of(p, ctl.workspace)
            assert out <= envelope + 1e-9, "the commanded tool left (or went further out of) the workspace"
            p_prev, envelope = p, allowed(out, envelope)


def test_far_goals_in_a_large_box_never_exceed_the_tool_speed(tmp_path):
    # the case: the drawer scene with a large workspace box, following far goals
    text = (ROOT / "scenes" / "drawer.yaml").read_text()
    old = "box: {start: [0.58, -0.3, 0.03], size: [0.22, 0.6, 0.3]}"
    assert old in text
    f = tmp_path / "drawer.yaml"
    f.write_text(text.replace(old, "box: {start: [0.2, -0.7, 0.0], size: [0.7, 1.4, 0.8]}"))
    scene = load_scene(f)
    engine = Engine(load_behaviour(ROOT / "behaviours" / "thesis.yaml", scene), scene)
    ctl = engine.controller
    p_prev = ctl.ik.fk(ctl.q_cmd)[:3, 3]
    worst = 0.0
    rng = np.random.default_rng(4)
    t = 0.0
    for k in range(8):
        ws = engine.ctx.mapping.active
        engine.ctx.target = ws.box_start + rng.random(3) * ws.box_size  # a far goal, each second
        for _ in range(100):
            t += engine.arm.period
            engine.last_hand_t = t  # a hand is in view: the arm is not held
            engine.step(t, [])
            p = ctl.ik.fk(ctl.q_cmd)[:3, 3]
            worst = max(worst, np.linalg.norm(p - p_prev) / engine.arm.period)
            p_prev = p
    engine.close()
    assert worst <= engine.settings["max_speed"] * (1 + 1e-6)


def test_after_a_workspace_switch_the_target_is_inside_the_new_box_at_once():
    scene = load_scene(ROOT / "scenes" / "all_tasks.yaml")
    engine = Engine(load_behaviour(ROOT / "behaviours" / "thesis.yaml", scene), scene)
    ctl = engine.controller
    t = 0.0
    engine.ctx.mapping = engine.ctx.mapping.with_(workspace="table")
    engine.ctx.target = np.array([0.5, 0.3, 0.3])
    for _ in range(30):  # mid-motion
        t += engine.arm.period
        engine.last_hand_t = t
        engine.step(t, [])
    switch_workspace(engine.ctx, "above")
    ws = engine.ctx.mapping.active
    p_prev = ctl.ik.fk(ctl.q_cmd)[:3, 3]
    out_prev = out_of(p_prev, ws)
    assert out_prev > 0.05  # the arm is in the old box, far from the new one
    envelope = allowed(out_prev, np.inf)
    for _ in range(300):
        t += engine.arm.period
        engine.last_hand_t = t
        tick = engine.step(t, [])
        assert out_of(tick.target, ws) < 1e-9, "the commanded target stayed outside the new box"
        p = ctl.ik.fk(ctl.q_cmd)[:3, 3]
        assert np.linalg.norm(p - p_prev) <= engine.settings["max_speed"] * engine.arm.period * (1 + 1e-6)
        out_prev = out_of(p, ws)
        assert out_prev <= envelope + 1e-9
        p_prev, envelope = p, allowed(out_prev, envelope)
    assert out_prev <= BOX_TOL_M  # and the arm got there
    engine.close()
