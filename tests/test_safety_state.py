"""The arm's joint state is a sensor to validate: the guard's verdicts on plausible, out-of-limit
and discontinuous samples, and the stream's trust (see gesturefsm/robot/ros2/trust.py)."""

import numpy as np

from gesturefsm.robot.armfile import joint_limits
from gesturefsm.robot.ros2.config import LBR_JOINTS
from gesturefsm.robot.ros2.trust import StateGuard

LIM = joint_limits()
P = 0.01  # the sample period (s)


def guard(trust_s=0.3):
    return StateGuard(LBR_JOINTS, LIM.lower, LIM.upper, max_joint_speed=1.5, trust_s=trust_s)


def test_a_plausible_stream_is_trusted_after_trust_s_and_not_before():
    g = guard()
    q = np.zeros(7)
    for k in range(40):
        assert g.offer(q + 0.01 * k, k * P).taken  # 1 rad/s: within the 1.5 rad/s limit
        assert g.trusted(k * P) == (k * P >= 0.3 - 1e-9)
    assert g.faults == 0


def test_a_sample_beyond_the_joint_limits_is_refused_naming_the_joint_and_value():
    g = guard()
    q = np.zeros(7)
    q[0] = 50.436
    v = g.offer(q, 0.0)
    assert not v.taken
    assert v.fault == "lbr_A1 = 50.436 rad, outside its limits [-2.967, 2.967]"
    assert not g.trusted(10.0)


def test_a_jump_faster_than_the_arm_is_refused_and_breaks_trust_until_calm_again():
    g = guard()
    for k in range(40):
        g.offer(np.zeros(7), k * P)
    assert g.trusted(39 * P)
    q = np.zeros(7)
    q[3] = 0.6
    v = g.offer(q, 40 * P)
    assert not v.taken and v.fault.startswith("lbr_A4 jumped 0.000 -> 0.600 rad in 10.0 ms (at most 0.050 rad")
    assert not g.trusted(40 * P)
    # the real arm again: a jump back, refused too (either may be the stranger)
    assert not g.offer(np.zeros(7), 41 * P).taken
    for k in range(42, 80):
        g.offer(np.zeros(7), k * P)
    assert g.trusted(79 * P) and g.faults == 2


def test_two_publishers_alternating_are_never_trusted():
    g = guard()
    real, fake = np.zeros(7), np.full(7, 0.6)
    t = 0.0
    for k in range(1000):  # the stranger at 5 kHz, the arm at 100 Hz
        t += 0.0002
        g.offer(real if k % 50 == 0 else fake, t)
        assert not g.trusted(t)
    assert g.faults == 39  # each of the arm's 20 samples breaks the stream twice, but the first


def test_after_a_long_gap_the_arm_may_be_anywhere_it_could_have_moved():
    g = guard()
    g.offer(np.zeros(7), 0.0)
    assert g.offer(np.full(7, 1.0), 2.0).taken  # 2 s at 3 rad/s: a restart, not a stranger
