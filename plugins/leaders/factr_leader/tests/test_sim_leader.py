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
    drift = np.degrees(np.abs(log["q"] - np.asarray(pose))).max(axis=0)  # worst over the 3 s, per joint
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


def test_reset_to_starts_an_episode_at_rest_with_the_clock_at_zero():
    leader = SimLeader(SimLeader.Config())
    leader.connect()
    leader.set_operator_target(np.asarray(POSES[0]) + 0.3, gripper=1.0)
    run_loop(leader, [GravityTerm(GravityTerm.Config())], seconds=0.5)
    assert leader.sim_time > 0.4
    leader.reset_to(POSES[2], gripper=0.25)
    s = leader.read()
    np.testing.assert_allclose(s.q, POSES[2])
    np.testing.assert_array_equal(s.dq, np.zeros(7))
    assert s.t == 0.0 and s.gripper == pytest.approx(0.25)
    # the old hand target is gone: with gravity compensated nothing pulls the arm away
    run_loop(leader, [GravityTerm(GravityTerm.Config())], seconds=1.0)
    assert np.degrees(np.abs(leader.read().q - POSES[2])).max() < 1.0


def test_clock_follows_the_session_at_any_tick_length():
    leader = SimLeader(SimLeader.Config(timestep_s=0.0005))
    leader.connect()
    dt = 1.0 / 300.0  # 6.67 physics steps per tick
    for _ in range(300):
        leader.advance(dt)
    assert leader.sim_time == pytest.approx(1.0, abs=1e-9)
    assert leader.data.time == pytest.approx(1.0, abs=0.0005)  # physics within one step of the clock


def test_cartesian_hand_brings_the_end_effector_to_the_target_pose():
    leader = SimLeader(SimLeader.Config(hand={"mode": "cartesian"}))
    leader.connect()
    target = np.asarray(POSES[0]) + np.array([0.2, 0.15, 0.0, 0.2, 0.1, -0.15, 0.2])
    leader.set_operator_target(target)
    p0, _ = leader.dynamics.ee_pose(leader.read().q)
    p_t, R_t = leader.dynamics.ee_pose(target)
    assert np.linalg.norm(p_t - p0) > 0.03
    run_loop(leader, [GravityTerm(GravityTerm.Config())], seconds=3.0)
    p, R = leader.dynamics.ee_pose(leader.read().q)
    assert np.linalg.norm(p - p_t) < 0.003  # m: the hand holds the handle where the target puts it
    angle = np.arccos(np.clip((np.trace(R_t.T @ R) - 1) / 2, -1, 1))
    assert angle < 0.05
    assert np.linalg.norm(leader.hand_wrench[:3]) < 0.5  # at rest only friction is left for the hand
