"""The simulated iiwa, as a user drives it: IK, the controller's guarantees, scenes and their physics."""

import json

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import ConfigError
from gesturefsm.robot.controller import Controller
from gesturefsm.robot.ik import IKSolver
from gesturefsm.robot.mapping import WorkspaceMapping
from gesturefsm.robot.scene import load_scene
from gesturefsm.robot.sim import Simulation
from conftest import at

DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # tool pointing down (xyzw)


@pytest.fixture(scope="module")
def ik():
    return IKSolver()


def test_numpy_kinematics_equal_pytorch_kinematics(ik):
    q = np.random.default_rng(0).uniform(-2, 2, (16, 7))
    J, T = ik.jacobian(q)
    Jt, Tt = ik.jacobian_torch(q)
    np.testing.assert_allclose(J, Jt, atol=1e-12)
    np.testing.assert_allclose(T, Tt, atol=1e-12)
    J1, T1 = ik.jacobian(q[3])  # the single-configuration fast path
    np.testing.assert_allclose(J1[0], Jt[3], atol=1e-12)
    np.testing.assert_allclose(T1[0], Tt[3], atol=1e-12)


def test_kinematics_of_joints_about_any_axis_equal_pytorch_kinematics():
    # the iiwa turns about z only; a chain with tilted axes takes the general (Rodrigues) path
    import pytorch_kinematics as pk
    import torch

    from gesturefsm.robot.ik import ChainKinematics

    links = "".join(f'<link name="l{i}"/>' for i in range(4))
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="0.1 0.02 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="{axis}"/>'
        f'<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
        for i, axis in enumerate(("0 1 0", "0.6 0 0.8", "0 0 1"))
    )
    urdf = f'<robot name="tilted">{links}{joints}</robot>'
    chain = pk.build_serial_chain_from_urdf(urdf.encode(), "l3").to(dtype=torch.float64)
    kin = ChainKinematics(chain)
    q = np.array([0.4, -1.1, 2.0])
    J, T = kin.jacobian(q)
    Jt = chain.jacobian(torch.as_tensor(q[None])).numpy()
    Tt = chain.forward_kinematics(torch.as_tensor(q[None])).get_matrix().numpy()
    np.testing.assert_allclose(T[0], Tt[0], atol=1e-12)
    np.testing.assert_allclose(J[0], Jt[0], atol=1e-12)


def test_a_tracking_solve_takes_the_same_steps_as_a_batch_of_seeds(ik):
    # a tracking solve (one seed, every tick) runs its own fast path: the same algorithm as the batch
    rng = np.random.default_rng(3)
    for _ in range(5):
        seed, goal = rng.uniform(-1.5, 1.5, 7), np.array([0.5, 0.1, 0.3]) + rng.uniform(-0.1, 0.1, 3)
        for quat in (None, DOWN):
            one = ik.solve(goal, quat, seed_q=seed, restarts=0)
            two = ik.solve_many(np.stack([seed, seed]), goal, quat)[0]
            assert one.iterations == two.iterations and one.converged == two.converged
            np.testing.assert_allclose(one.q, two.q, atol=1e-9)


def test_an_unconverged_result_reports_the_errors_of_the_joints_it_returns(ik):
    r = ik.solve(np.array([1.5, 0.0, 0.3]), DOWN, restarts=0)  # out of reach
    assert not r.converged
    T = ik.fk(r.q)
    assert r.pos_err_m == pytest.approx(np.linalg.norm(T[:3, 3] - [1.5, 0.0, 0.3]), abs=1e-12)


def test_ik_reaches_random_reachable_goals_within_1mm_and_1deg(ik):
    from gesturefsm.robot.ikbench import reachable_goals

    for q, p, quat in reachable_goals(ik, 40, seed=3):
        r = ik.solve(p, quat, seed_q=q + 0.05)
        assert r.converged and r.pos_err_m <= 1e-3 and r.rot_err_rad <= np.radians(1)
        assert np.all(r.q >= ik.limits.lower) and np.all(r.q <= ik.limits.upper)
        assert r.manipulability > 0


def test_position_only_goal_and_an_unreachable_one(ik):
    r = ik.solve(np.array([0.5, 0.1, 0.3]))
    assert r.converged and r.pos_err_m < 1e-3
    far = ik.solve(np.array([2.0, 0.0, 0.1]), seed_q=np.zeros(7))
    assert not far.converged and far.pos_err_m > 0.5
    with pytest.raises(ValueError, match="must be 3 finite numbers"):
        ik.solve(np.array([np.nan, 0, 0.2]))


def test_ik_command(capsys):
    assert main(["ik", "--pos", "0.5", "0", "0.2", "--quat", "1", "0", "0", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["converged"] and len(out["q"]) == 7 and out["pos_err_m"] < 1e-3 and "ms" in out
    assert main(["ik", "--pos", "3", "0", "0", "--json"]) == 1


@pytest.fixture()
def world():
    sim = Simulation(load_scene("scenes/all_tasks.yaml"))
    yield sim, Controller(sim)
    sim.close()


def _run(ctl, pos, quat=DOWN, ticks=400):
    ctl.set_goal(np.asarray(pos, float), quat)
    for _ in range(ticks):
        st = ctl.tick()
        if st.status in ("reached", "blocked"):
            break
    return st


def test_nan_and_unreachable_goals_never_move_the_arm(world):
    sim, ctl = world
    before = sim.tool_pose()[0]
    assert ctl.set_goal(np.array([np.nan, 0.0, 0.2]), DOWN).status == "invalid"
    assert ctl.set_goal(np.array([0.5, 0.0, 0.2]), np.array([np.inf, 0, 0, 1])).status == "invalid"
    assert ctl.set_goal(np.array([3.0, 0.0, 0.2]), DOWN).status == "unreachable"
    for _ in range(100):
        ctl.tick()
    assert np.linalg.norm(sim.tool_pose()[0] - before) < 1e-3


def test_joint_speed_acceleration_and_position_limits_hold(world):
    sim, ctl = world
    lim = ctl.limits
    prev_q, prev_v = ctl.q_cmd.copy(), np.zeros(7)
    dt = sim.period
    rng = np.random.default_rng(1)
    for k in range(6):
        ctl.set_goal(rng.uniform([0.3, -0.4, 0.05], [0.7, 0.4, 0.4]), DOWN)
        for _ in range(60):
            ctl.tick()
            v = (ctl.q_cmd - prev_q) / dt
            assert np.all(np.abs(v) <= lim.velocity + 1e-9)
            assert np.all(np.abs(v - prev_v) <= lim.acceleration * dt + 1e-6)
            assert np.all(ctl.q_cmd >= lim.lower) and np.all(ctl.q_cmd <= lim.upper)
            assert np.all(sim.q() >= lim.lower - 1e-3) and np.all(sim.q() <= lim.upper + 1e-3)
            prev_q, prev_v = ctl.q_cmd.copy(), v


def test_pick_a_box_and_place_it_in_its_goal(world):
    sim, ctl = world
    box = sim.scene.boxes[0]
    assert sim.attach() is None  # nothing in reach: suction does nothing
    assert _run(ctl, box.action_point + [0, 0, 0.05]).status == "reached"
    assert _run(ctl, box.action_point + [0, 0, 0.002]).status == "reached"
    assert sim.attach() == "box_a"
    _run(ctl, box.action_point + [0, 0, 0.10])
    assert sim.box_position("box_a")[2] > 0.07  # it came up with the tool
    _run(ctl, np.r_[box.goal.center[:2], 0.10])
    _run(ctl, np.r_[box.goal.center[:2], 0.053])
    assert sim.release() == "box_a"
    for _ in range(60):
        ctl.tick()
    assert box.goal.contains(sim.box_position("box_a"))
    assert sim.contacts() == []


def test_a_socket_follows_the_tool_and_stops_at_its_limit(world):
    sim, ctl = world
    d = sim.scene.drawers[0]
    handle = d.handle_point(1)
    _run(ctl, handle + [-0.05, 0, 0], np.array([0, 0.7071068, 0, 0.7071068]))
    _run(ctl, handle, np.array([0, 0.7071068, 0, 0.7071068]))
    assert sim.attach() == "drawer"
    for k in range(1, 13):  # pull 24 cm, 2 cm at a time as a hand would
        _run(ctl, handle + d.axis_vec * 0.02 * k, np.array([0, 0.7071068, 0, 0.7071068]), ticks=60)
    assert sim.socket_opening("drawer", 1) == pytest.approx(d.travel, abs=0.005)  # the limit is 20 cm
    assert sim.socket_opening("drawer", 0) < 0.005 and sim.socket_opening("drawer", 2) < 0.005
    sim.release()
    opened = sim.socket_opening("drawer", 1)
    for _ in range(100):
        ctl.tick()
    assert sim.socket_opening("drawer", 1) == pytest.approx(opened, abs=0.005)  # stays where it was left


def test_a_button_clicks_down_and_springs_back(world):
    sim, ctl = world
    b = sim.scene.buttons[0]
    _run(ctl, b.action_point + [0, 0, 0.04])
    _run(ctl, b.action_point - [0, 0, b.travel * 1.2], ticks=150)
    assert sim.button_position(b.name) < -0.7 * b.travel
    assert sim.clicks(b.name) == 1
    _run(ctl, b.action_point + [0, 0, 0.04])
    for _ in range(50):
        ctl.tick()
    assert sim.button_position(b.name) > -0.2 * b.travel and sim.clicks(b.name) == 1
    assert sim.clicks("button_2") == 0


def test_mapping_clamps_to_the_interaction_box_and_the_workspace():
    m = WorkspaceMapping()
    centre = m.position(np.array([0.0, 0.2, 0.0]))
    assert m.active.contains(centre)
    far = m.position(np.array([5.0, 5.0, -5.0]))
    assert m.active.contains(far)
    np.testing.assert_allclose(m.position(np.array([0.05, 0.2, 0.0])) - centre, [0, -0.05, 0], atol=1e-9)
    half = m.with_(scale=0.5)
    np.testing.assert_allclose(
        half.position(np.array([0.05, 0.2, 0.0])) - half.position(m.box_center), [0, -0.025, 0], atol=1e-9
    )
    assert m.with_(fixed_orientation=False).orientation(
        np.array([0, 0, -1.0]), np.array([0, -1.0, 0])
    ) == pytest.approx(DOWN)
    with pytest.raises(ConfigError, match="unknown workspace 'ceiling'"):
        m.with_(workspace="ceiling")


@pytest.mark.parametrize(
    "body, message",
    [
        ("boxes:\n  - {name: b, position: [0.5, 0]}\n", "s.yaml:3: object 'b'.position must be a list of 3 numbers"),
        ("boxes:\n  - {name: b, position: [0.5, 0, 0], mass: -1}\n", "s.yaml:3: object 'b'.mass must be >= 0.001"),
        (
            "drawers:\n  - {name: d, position: [0.8, 0, 0], travel: 0.5}\n",
            "s.yaml:3: object 'd'.travel 0.5 m is more than the drawer is deep",
        ),
        (
            "buttons:\n  - {name: x, position: [0.5, 0, 0], colour: red}\n",
            "s.yaml:3: object 'x': unknown field 'colour'",
        ),
        ("mapping: {workspace: ceiling}\n", "s.yaml:2: mapping.workspace 'ceiling' is not defined"),
    ],
)
def test_scene_errors_name_file_and_line(tmp_path, body, message):
    path = tmp_path / "s.yaml"
    path.write_text("version: 1\n" + body)
    with pytest.raises(ConfigError) as e:
        load_scene(path)
    assert str(e.value).startswith(at(tmp_path, message))


def test_shipped_scenes_check(capsys):
    for name in ("pick_place", "drawer", "button", "all_tasks"):
        assert main(["check", f"scenes/{name}.yaml"]) == 0
    assert capsys.readouterr().out.count("ok (scene)") == 4
