"""Force feedback: the follower's external torque reaches the operator's hand, scaled per joint, fading when
stale, and in a closed loop with a follower pressing a wall it opposes the operator."""

import numpy as np
import pytest

from factr_api.errors import ConfigError
from factr_api.interfaces import TorqueContext
from factr_api.types import FollowerState, LeaderState
from factr_leader.sim.leader import SimLeader
from factr_leader.terms.force_feedback import ForceFeedbackTerm, staleness_fade
from factr_leader.terms.gravity import GravityTerm
from factr_leader.testing import PANDA_TORQUE_LIMITS, PandaLimits, run_loop
from factr_toy_arm.arm import ToyArm

HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def _leader(**kw):
    leader = SimLeader(SimLeader.Config(**kw))
    leader.connect()
    return leader


def test_k_fp_is_the_per_joint_leader_to_follower_torque_ratio():
    leader = _leader()
    term = ForceFeedbackTerm(ForceFeedbackTerm.Config())
    term.bind(leader, PandaLimits())
    np.testing.assert_allclose(term.k_fp, leader.torque_limits / PANDA_TORQUE_LIMITS)
    assert term.k_fp[1] == pytest.approx(3.0 / 87.0) and term.k_fp[6] == pytest.approx(1.0 / 12.0)
    override = ForceFeedbackTerm(ForceFeedbackTerm.Config(k_fp=0.2))
    override.bind(leader, None)
    np.testing.assert_allclose(override.k_fp, 0.2)
    with pytest.raises(ConfigError, match="needs a follower"):
        ForceFeedbackTerm(ForceFeedbackTerm.Config()).bind(leader, None)


def test_formula_with_damping_and_staleness_fade():
    leader = _leader()
    term = ForceFeedbackTerm(ForceFeedbackTerm.Config(mu_f=0.5, k_fd=0.1, stale_after_s=0.05, fade_s=0.05))
    term.bind(leader, PandaLimits())
    tau_ext = np.array([10.0, -20.0, 5.0, 30.0, -2.0, 1.0, 3.0])
    dq = np.linspace(-0.5, 0.5, 7)
    ls = LeaderState(t=0.0, q=HOME, dq=dq)
    fs = FollowerState(t=0.0, q=HOME, dq=np.zeros(7), tau_ext=tau_ext)
    full = 0.5 * term.k_fp * tau_ext - 0.1 * dq
    for age, fade in ((0.0, 1.0), (0.05, 1.0), (0.075, 0.5), (0.1, 0.0), (5.0, 0.0), (float("inf"), 0.0)):
        out = term.compute(TorqueContext(t=0.0, dt=0.002, leader=ls, follower=fs, follower_age=age))
        np.testing.assert_allclose(out, fade * 0.5 * term.k_fp * tau_ext - 0.1 * dq, atol=1e-12)
    corrupt = FollowerState(t=0.0, q=HOME, dq=np.zeros(7), tau_ext=np.r_[np.nan, tau_ext[1:]])
    np.testing.assert_allclose(term.compute(TorqueContext(t=0.0, dt=0.002, leader=ls, follower=corrupt,
                                                          follower_age=0.0)), -0.1 * dq)
    no_follower = term.compute(TorqueContext(t=0.0, dt=0.002, leader=ls, follower=None))
    np.testing.assert_allclose(no_follower, -0.1 * dq)
    assert np.abs(full).max() > 0.1
    assert staleness_fade(float("nan"), 0.05, 0.05) == 0.0


def test_operator_feels_the_configured_torque_while_holding_the_leader():
    """The hand holds the leader at a pose while the follower reports a constant contact torque: at rest the
    hand must supply exactly -mu_f * K_fp * tau_ext (gravity is compensated)."""
    leader = _leader(initial_q=HOME.tolist())
    leader.set_operator_target(HOME)
    tau_ext = np.array([0.0, -20.0, 0.0, 15.0, 0.0, 3.0, 0.0])
    ff = ForceFeedbackTerm(ForceFeedbackTerm.Config(mu_f=0.5))
    state = FollowerState(t=0.0, q=HOME, dq=np.zeros(7), tau_ext=tau_ext)
    run_loop(leader, [GravityTerm(GravityTerm.Config()), ff], seconds=3.0, follower_state=lambda t, s: state)
    expected = -0.5 * (leader.torque_limits / PANDA_TORQUE_LIMITS) * tau_ext
    np.testing.assert_allclose(leader.hand_torque, expected, atol=0.025)  # 0.02 N·m servo dry friction
    assert np.abs(expected).max() > 0.3  # the test would see a missing term


def _teleop_against_a_wall(with_feedback: bool, mu_f: float = 1.0):
    """Leader joint 2 drives a toy follower joint that meets a wall; its tau_ext comes back on leader joint 2."""
    wall = -0.5
    follower = ToyArm(ToyArm.Config(wall_angle=wall, wall_stiffness=60.0, initial_q=[HOME[1], 0.0]))
    follower.connect()
    leader = _leader(initial_q=HOME.tolist())
    target = HOME.copy()
    target[1] = 0.1  # the operator pushes 0.6 rad past the wall
    leader.set_operator_target(target)
    k_fp = np.zeros(7)
    k_fp[1] = leader.torque_limits[1] / follower.torque_limits[0]
    terms = [GravityTerm(GravityTerm.Config())]
    if with_feedback:
        terms.append(ForceFeedbackTerm(ForceFeedbackTerm.Config(mu_f=mu_f, k_fp=k_fp.tolist())))
    feedback = {}

    def follower_state(t, s):
        follower.command([s.q[1], 0.0])
        follower.advance(0.002)
        f = follower.read()
        tau = np.zeros(7)
        tau[1] = f.tau_ext[0]
        feedback["tau_ext"] = f.tau_ext[0]
        return FollowerState(t=f.t, q=HOME, dq=np.zeros(7), tau_ext=tau)

    log = run_loop(leader, terms, seconds=3.0, follower_state=follower_state)
    return log, leader, feedback["tau_ext"], k_fp[1]


def test_feedback_opposes_the_operator_when_the_follower_presses_a_wall():
    free_log, free_leader, free_tau, _ = _teleop_against_a_wall(False)
    ff_log, ff_leader, ff_tau, k = _teleop_against_a_wall(True, mu_f=1.0)
    assert free_tau < -1.0 and ff_tau < -1.0  # the follower is in contact in both runs
    # Without feedback the hand meets no resistance and the leader reaches the target.
    assert abs(free_leader.hand_torque[1]) < 0.03
    # With feedback the leader is pushed back and the hand must push with what the wall returns, scaled.
    assert ff_log["q"][-1][1] < free_log["q"][-1][1] - 0.05
    assert ff_leader.hand_torque[1] > 0.1
    assert ff_leader.hand_torque[1] == pytest.approx(-k * ff_tau, abs=0.03)
