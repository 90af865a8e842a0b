"""Friction compensation has the configured amplitude, frequency and slopes; the gripper EMA is the paper's."""

import numpy as np
import pytest

from factr_api.interfaces import TorqueContext
from factr_api.types import FollowerState, LeaderState
from factr_leader.sim.leader import SimLeader
from factr_leader.terms.friction import FrictionTerm
from factr_leader.terms.gripper_feedback import GripperFeedbackTerm
from factr_leader.testing import run_loop


def _ctx(t, dq, follower=None, age=0.0):
    dq = np.asarray(dq, dtype=float)
    return TorqueContext(t=t, dt=0.002, leader=LeaderState(t=t, q=np.zeros(dq.size), dq=dq), follower=follower,
                         follower_age=age)


def test_static_dither_has_the_configured_amplitude_and_frequency():
    mu_s = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07]
    term = FrictionTerm(FrictionTerm.Config(mu_s=mu_s, mu_c=0.0, mu_v=0.0, static_frequency_hz=37.0))
    rate = 1000.0
    t = np.arange(2000) / rate
    out = np.array([term.compute(_ctx(ti, np.zeros(7))) for ti in t])
    np.testing.assert_allclose(out.max(axis=0), mu_s, rtol=1e-3)
    np.testing.assert_allclose(out.min(axis=0), -np.asarray(mu_s), rtol=1e-3)
    spectrum = np.abs(np.fft.rfft(out[:, 3]))
    freqs = np.fft.rfftfreq(t.size, 1.0 / rate)
    assert freqs[np.argmax(spectrum)] == pytest.approx(37.0, abs=0.5)


def test_default_dither_flips_sign_every_500_hz_tick():
    term = FrictionTerm(FrictionTerm.Config(mu_s=0.02, mu_c=0.0, mu_v=0.0))
    out = np.array([term.compute(_ctx(k / 500.0, np.zeros(7)))[0] for k in range(10)])
    np.testing.assert_allclose(out, 0.02 * (-1.0) ** np.arange(10), atol=1e-12)


def test_dither_only_below_the_static_velocity_and_kinetic_terms_above():
    term = FrictionTerm(FrictionTerm.Config(mu_s=0.05, mu_c=[0.1, 0.2, 0.1, 0.2, 0.1, 0.1, 0.1], mu_v=0.03,
                                            static_velocity=0.1))
    dq = np.array([0.5, -0.5, 0.05, -2.0, 0.0, 0.09, -0.11])
    out = term.compute(_ctx(0.0, dq))  # cos(0) = 1
    mu_c = np.array([0.1, 0.2, 0.1, 0.2, 0.1, 0.1, 0.1])
    expected = mu_c * np.sign(dq) + 0.03 * dq + np.where(np.abs(dq) < 0.1, 0.05, 0.0)
    np.testing.assert_allclose(out, expected)
    smooth = FrictionTerm(FrictionTerm.Config(mu_s=0.0, mu_c=0.1, mu_v=0.0, coulomb_smoothing=0.01))
    np.testing.assert_allclose(smooth.compute(_ctx(0.0, [0.005] * 7)), 0.1 * np.tanh(0.5))


def test_friction_compensation_makes_the_sim_leader_easier_to_move():
    """A weak, constant operator push: with compensation the servo friction no longer eats it."""

    def moved(terms):
        leader = SimLeader(SimLeader.Config(gravity=False, hand={"mode": "off"}, joint_friction=0.03,
                                            joint_damping=0.02))
        leader.connect()
        push = np.zeros(7)
        push[0] = 0.035  # just above the 0.03 N·m dry friction
        q0 = leader.read().q[0]
        leader.set_operator_push(push)
        log = run_loop(leader, terms, seconds=1.0)
        return log["q"][-1][0] - q0

    bare = moved([])
    compensated = moved([FrictionTerm(FrictionTerm.Config(mu_s=0.0, mu_c=0.03, mu_v=0.02))])
    assert compensated > 3 * max(bare, 1e-3)


def test_gripper_ema_matches_the_formula():
    term = GripperFeedbackTerm(GripperFeedbackTerm.Config(alpha=0.1, k_h=0.4))
    rng = np.random.default_rng(0)
    currents = rng.uniform(0.0, 1.5, 50)
    prev = 0.0
    for i, c in enumerate(currents):
        fs = FollowerState(t=0.0, q=np.zeros(7), dq=np.zeros(7), gripper_current=float(c))
        out = term.compute(_ctx(i * 0.002, np.zeros(7), follower=fs))
        expected = 0.1 * (-0.4 * c) + 0.9 * prev
        assert out == pytest.approx(expected, abs=1e-12)
        prev = expected
    term.reset()
    fs = FollowerState(t=0.0, q=np.zeros(7), dq=np.zeros(7), gripper_current=1.0)
    assert term.compute(_ctx(0.0, np.zeros(7), follower=fs)) == pytest.approx(-0.04)
    # a stale current counts as zero: the push decays by (1 - alpha) per tick
    assert term.compute(_ctx(0.0, np.zeros(7), follower=fs, age=1.0)) == pytest.approx(-0.036)
    nan = FollowerState(t=0.0, q=np.zeros(7), dq=np.zeros(7), gripper_current=float("nan"))
    assert term.compute(_ctx(0.0, np.zeros(7), follower=nan)) == pytest.approx(-0.036 * 0.9)
    assert GripperFeedbackTerm.target == "gripper"


def test_gripper_feedback_pushes_the_trigger_open_against_the_finger():
    leader = SimLeader(SimLeader.Config(hand={"mode": "joint"}))
    leader.connect()
    q0 = leader.read().q
    leader.set_operator_target(q0, gripper=0.8)
    state = FollowerState(t=0.0, q=q0, dq=np.zeros(7), gripper_current=1.0)
    from factr_leader.terms.gravity import GravityTerm

    free = run_loop(leader, [GravityTerm(GravityTerm.Config())], seconds=2.0)["gripper"][-1]
    leader.reset_to(q0, 0.0)
    leader.set_operator_target(q0, gripper=0.8)
    terms = [GravityTerm(GravityTerm.Config()), GripperFeedbackTerm(GripperFeedbackTerm.Config(k_h=0.1))]
    pushed = run_loop(leader, terms, seconds=2.0, follower_state=lambda t, s: state)["gripper"][-1]
    # EMA converges to -k_h I = -0.1 N·m; the 0.5 N·m/rad finger spring yields 0.2 rad = 1/3 of the trigger range
    assert free == pytest.approx(0.8, abs=0.03)
    assert pushed == pytest.approx(0.8 - 0.2 / 0.6, abs=0.04)
    assert leader.trigger_torque == pytest.approx(0.1, abs=0.01)
