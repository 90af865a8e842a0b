"""Joint-limit avoidance: the paper's repulsive potential, bounded by the servo limit, keeps a pushed joint inside
the follower's range."""

import numpy as np
import pytest

from factr_api.errors import ConfigError
from factr_api.interfaces import TorqueContext
from factr_api.types import LeaderState
from factr_leader.sim.leader import SimLeader
from factr_leader.terms.gravity import GravityTerm
from factr_leader.terms.joint_limits import JointLimitsTerm
from factr_leader.testing import PANDA_LOWER, PANDA_UPPER, PandaLimits, run_loop

HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def _term(**kw):
    leader = SimLeader(SimLeader.Config())
    term = JointLimitsTerm(JointLimitsTerm.Config(**kw))
    term.bind(leader, PandaLimits())
    return term, leader


def _tau(term, q):
    return term.compute(TorqueContext(t=0.0, dt=0.002, leader=LeaderState(t=0.0, q=q, dq=np.zeros(7))))


def test_negative_gradient_of_the_potential_inside_the_margin_and_zero_outside():
    eta, margin = 2e-5, 0.15
    term, leader = _term(eta=eta, margin=margin)
    for d in (0.14, 0.1, 0.05, 0.03):
        q = HOME.copy()
        q[0] = PANDA_LOWER[0] + d
        q[3] = PANDA_UPPER[3] - d
        tau = _tau(term, q)
        # U = eta / (2 d^2): -dU/dq = +eta/d^3 at the lower limit, -eta/d^3 at the upper limit
        assert tau[0] == pytest.approx(min(eta / d**3, 1.0))
        assert tau[3] == pytest.approx(-min(eta / d**3, 3.0))
        # and it is the numerical -dU/dq
        u = lambda x: 0.5 * eta / (x - PANDA_LOWER[0]) ** 2  # noqa: E731
        if eta / d**3 < 1.0:
            h = 1e-7
            assert tau[0] == pytest.approx(-(u(q[0] + h) - u(q[0] - h)) / (2 * h), rel=1e-4)
    np.testing.assert_array_equal(_tau(term, HOME), np.zeros(7))  # HOME is far from every limit


def test_bounded_by_the_servo_limit_even_at_and_past_the_limit():
    term, leader = _term(max_torque_fraction=0.8)
    for offset in (1e-4, 0.0, -0.2):
        q = HOME.copy()
        q[1] = PANDA_LOWER[1] + offset
        q[5] = PANDA_UPPER[5] - offset
        tau = _tau(term, q)
        assert tau[1] == pytest.approx(0.8 * leader.torque_limits[1])
        assert tau[5] == pytest.approx(-0.8 * leader.torque_limits[5])
        assert np.all(np.abs(tau) <= 0.8 * leader.torque_limits + 1e-12)


def _push_elbow(with_term: bool):
    start = HOME.copy()
    start[3] = -0.5
    leader = SimLeader(SimLeader.Config(initial_q=start.tolist()))
    leader.connect()

    def operator(s, out):
        # The operator's hand moves the elbow at 0.5 rad/s towards 0.3 rad, 0.37 rad past the Panda's joint-4
        # upper limit (-0.0698), and keeps pushing there.
        target = start.copy()
        target[3] = min(-0.5 + 0.5 * s.t, 0.3)
        leader.set_operator_target(target)

    terms = [GravityTerm(GravityTerm.Config())]
    if with_term:
        terms.append(JointLimitsTerm(JointLimitsTerm.Config()))
    log = run_loop(leader, terms, seconds=3.0, on_tick=operator)
    return log["q"][:, 3]


def test_a_pushed_joint_stays_inside_the_follower_limit():
    free = _push_elbow(False)
    assert free[-1] > PANDA_UPPER[3] + 0.3  # nothing stops the leader without the term
    limited = _push_elbow(True)
    assert limited.max() < PANDA_UPPER[3]
    assert limited[-1] > PANDA_UPPER[3] - 0.1  # it went right up to the limit, not stopped far away


def test_limits_need_a_follower_or_explicit_values():
    leader = SimLeader(SimLeader.Config())
    with pytest.raises(ConfigError, match="needs a follower"):
        JointLimitsTerm(JointLimitsTerm.Config()).bind(leader, None)
    explicit = JointLimitsTerm(JointLimitsTerm.Config(lower=[-1.0] * 7, upper=[1.0] * 7))
    explicit.bind(leader, None)
    with pytest.raises(ConfigError, match="lower has 6 values"):
        JointLimitsTerm(JointLimitsTerm.Config(lower=[-1.0] * 6, upper=[1.0] * 7)).bind(leader, None)
