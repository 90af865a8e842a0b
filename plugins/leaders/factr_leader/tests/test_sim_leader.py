"""The simulated leader: gravity, the operator's hand, kinematic mode, torque handling."""

import numpy as np
import pytest

from factr_leader.sim.leader import SimLeader
from factr_leader.terms.gravity import GravityTerm
from factr_leader.testing import run_loop

POSES = [
    [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
    [0.5, 0.3, -0.4, -1.5, 0.6, 1.2, -0.3],
    [-0.8, 0.9, 0.5, -0.8, -0.7, 2.0, 0.4],
]


@pytest.mark.parametrize("pose", POSES)
def test_gravity_compensation_alone_holds_the_leader_still(pose):
    leader = SimLeader(SimLeader.Config(initial_q=pose, hand={"mode": "off"}))
    leader.connect()
    log = run_loop(leader, [GravityTerm(GravityTerm.Config())], seconds=3.0)
    drift = np.degrees(np.abs(log["q"][-1] - np.asarray(pose)))
    assert drift.max() < 2.0, drift


@pytest.mark.parametrize("pose", POSES[:2])
def test_without_gravity_compensation_the_leader_falls(pose):
    leader = SimLeader(SimLeader.Config(initial_q=pose, hand={"mode": "off"}))
    leader.connect()
    log = run_loop(leader, [], seconds=1.0)
    drift = np.degrees(np.abs(log["q"][-1] - np.asarray(pose)))
    assert drift.max() > 20.0, drift


def test_partial_gravity_gain_lets_the_arm_sag():
    leader = SimLeader(SimLeader.Config(initial_q=POSES[1], hand={"mode": "off"}))
    leader.connect()
    log = run_loop(leader, [GravityTerm(GravityTerm.Config(gain=0.5))], seconds=1.0)
    assert np.degrees(np.abs(log["q"][-1] - POSES[1])).max() > 5.0


def test_operator_hand_pulls_the_leader_to_the_target():
    leader = SimLeader(SimLeader.Config())
    leader.connect()
    target = np.asarray(POSES[0]) + np.array([0.3, -0.2, 0.2, 0.3, -0.3, 0.2, 0.4])
    leader.set_operator_target(target, gripper=0.7)
    log = run_loop(leader, [GravityTerm(GravityTerm.Config())], seconds=3.0)
    np.testing.assert_allclose(log["q"][-1], target, atol=0.02)  # only dry friction / the spring's ratio remain
    assert abs(log["gripper"][-1] - 0.7) < 0.05
    # the hand is a spring: its torque at rest is what friction leaves, small against the 3 N·m/rad pull
    assert np.abs(leader.hand_torque).max() < 0.05


def test_kinematic_mode_reads_the_operator_targets_exactly():
    leader = SimLeader(SimLeader.Config(mode="kinematic"))
    leader.connect()
    q0 = leader.read().q
    target = q0 + 0.1
    leader.set_operator_target(target, gripper=0.4)
    leader.write_torque(np.ones(7) * 0.5)  # recorded, moves nothing
    leader.advance(0.002)
    s = leader.read()
    np.testing.assert_array_equal(s.q, target)
    np.testing.assert_allclose(s.dq, 0.1 / 0.002)
    assert s.gripper == pytest.approx(0.4) and s.t == pytest.approx(0.002)
    np.testing.assert_allclose(leader.applied_torque, 0.5)
    leader.advance(0.002)
    np.testing.assert_array_equal(leader.read().q, target)
    np.testing.assert_allclose(leader.read().dq, 0.0)


def test_bad_operator_target_and_torque_are_refused():
    leader = SimLeader(SimLeader.Config())
    leader.connect()
    with pytest.raises(ValueError):
        leader.set_operator_target(np.full(7, np.nan))
    with pytest.raises(ValueError):
        leader.set_operator_target(np.zeros(6))
    with pytest.raises(ValueError):
        leader.write_torque(np.zeros(7), gripper_torque=float("nan"))


def test_servo_saturation_is_the_datasheet_stall_torque():
    leader = SimLeader(SimLeader.Config(hand={"mode": "off"}))
    leader.connect()
    sent = leader.write_torque(np.full(7, 10.0), gripper_torque=5.0)
    np.testing.assert_allclose(sent, [1.0, 3.0, 1.0, 3.0, 1.0, 1.0, 1.0])
    np.testing.assert_allclose(leader.data.ctrl[leader.idx.actuators], sent)
    assert leader.applied_gripper_torque == pytest.approx(1.0)
    leader.close()
    assert not leader.torque_enabled and np.all(leader.data.ctrl == 0)
