"""Null-space posture control: no end-effector wrench, and it moves the elbow to q_rest while a hand holds the
end effector."""

import numpy as np
import pytest

from factr_api.errors import ConfigError
from factr_api.interfaces import TorqueContext, TorqueTerm
from factr_api.types import LeaderState
from factr_leader.model.dynamics import PinocchioDynamics
from factr_leader.sim.leader import SimLeader
from factr_leader.terms.gravity import GravityTerm
from factr_leader.terms.null_space import NullSpaceTerm
from factr_leader.testing import run_loop

HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
DYN = PinocchioDynamics()


def _ctx(q, dq):
    return TorqueContext(t=0.0, dt=0.002, leader=LeaderState(t=0.0, q=q, dq=dq), dynamics=DYN)


def test_pseudoinverse_projector_gives_no_static_end_effector_wrench():
    term = NullSpaceTerm(NullSpaceTerm.Config(k_p=0.5, k_d=0.05))
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = HOME + rng.uniform(-0.6, 0.6, 7)
        dq = rng.normal(0, 0.5, 7)
        tau = term.compute(_ctx(q, dq))
        tau0 = -0.5 * (q - HOME) - 0.05 * dq
        jac = DYN.jacobian(q)
        if np.sqrt(np.linalg.det(jac @ jac.T)) < 2e-3:
            continue  # near-singular: damped, exactness not claimed
        assert np.linalg.norm(tau) > 1e-3 * np.linalg.norm(tau0)
        # J tau = 0, hence the least-squares EE wrench (J J^T)^-1 J tau that would produce it is zero too
        assert np.linalg.norm(jac @ tau) < 1e-9 * max(1.0, np.linalg.norm(tau0))


def test_dynamic_projector_gives_no_end_effector_acceleration():
    term = NullSpaceTerm(NullSpaceTerm.Config(projector="dynamic"))
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = HOME + rng.uniform(-0.5, 0.5, 7)
        tau = term.compute(_ctx(q, rng.normal(0, 0.5, 7)))
        acc = DYN.jacobian(q) @ DYN.inverse_mass_matrix(q) @ tau
        assert np.linalg.norm(acc) < 1e-6 * np.linalg.norm(DYN.inverse_mass_matrix(q) @ tau)


def test_bounded_at_a_singularity():
    term = NullSpaceTerm(NullSpaceTerm.Config(k_p=0.5, k_d=0.05))
    q = np.zeros(7)  # arm straight up: joints 1, 3, 5, 7 aligned, J loses rank
    jac = DYN.jacobian(q)
    assert np.linalg.matrix_rank(jac @ jac.T, tol=1e-8) < 6
    tau = term.compute(_ctx(q, np.full(7, 0.3)))
    tau0 = -0.5 * (q - HOME) - 0.05 * 0.3
    assert np.all(np.isfinite(tau)) and np.linalg.norm(tau) <= np.linalg.norm(tau0) + 1e-9


def test_undamped_at_a_singularity_is_the_exact_pseudo_inverse_projection():
    term = NullSpaceTerm(NullSpaceTerm.Config(k_p=0.5, k_d=0.05, damping=0.0))
    q = np.zeros(7)
    tau = term.compute(_ctx(q, np.full(7, 0.3)))
    jac = DYN.jacobian(q)
    tau0 = -0.5 * (q - HOME) - 0.05 * 0.3
    np.testing.assert_allclose(tau, tau0 - np.linalg.pinv(jac) @ jac @ tau0, atol=1e-9)
    assert np.linalg.norm(jac @ tau) < 1e-9


class _JointSpring(TorqueTerm):
    """The same PD to q_rest without the projection, to compare with."""

    type_name = "joint_spring"

    def compute(self, ctx):
        return -0.3 * (ctx.q - HOME) - 0.01 * ctx.dq


def _hold_end_effector(term, start):
    leader = SimLeader(SimLeader.Config(initial_q=start.tolist(), hand={"mode": "cartesian"}))
    leader.connect()
    leader.set_operator_target(start)  # the hand holds the end effector where it is
    log = run_loop(leader, [GravityTerm(GravityTerm.Config()), term], seconds=4.0)
    return leader, log


def test_elbow_goes_to_q_rest_while_the_hand_holds_the_end_effector_and_feels_nothing():
    # Start with the elbow swung away from rest, along the self-motion of the arm, EE pose unchanged.
    start = HOME + np.array([0.35, 0.0, -0.35, 0.0, 0.0, 0.0, 0.0])
    leader, log = _hold_end_effector(NullSpaceTerm(NullSpaceTerm.Config(q_rest=HOME.tolist())), start)
    p_start, _ = DYN.ee_pose(start)
    p_end, _ = DYN.ee_pose(log["q"][-1])
    jac = DYN.jacobian(start)
    n_proj = np.eye(7) - np.linalg.pinv(jac) @ jac

    def null_error(q):  # the part of (q - q_rest) the null-space term may correct
        return np.linalg.norm(n_proj @ (q - HOME))

    assert null_error(log["q"][-1]) < 0.35 * null_error(start)  # the elbow moved most of the way to rest
    assert np.linalg.norm(p_end - p_start) < 0.003  # the end effector stayed in the hand
    assert np.linalg.norm(leader.hand_wrench[:3]) < 0.15  # and the hand is not pushed (N)

    # Without the projection the same spring drags the end effector: the hand has to hold against it.
    spring_leader, _ = _hold_end_effector(_JointSpring(), start)
    spring_force = np.linalg.norm(spring_leader.hand_wrench[:3])
    assert spring_force > 0.2 and spring_force > 4 * np.linalg.norm(leader.hand_wrench[:3])


def test_q_rest_length_is_checked_against_the_arm():
    leader = SimLeader(SimLeader.Config())
    term = NullSpaceTerm(NullSpaceTerm.Config(q_rest=[0.0] * 6))
    with pytest.raises(ConfigError, match="q_rest has 6 values"):
        term.bind(leader)
    with pytest.raises(ValueError, match="q_rest has 6 values but the arm has 7"):
        NullSpaceTerm.Config(q_rest=[0.0] * 6).check_dof(7)
