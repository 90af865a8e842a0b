"""The joint-impedance law: the spring-damper numbers, rate limiting, and a closed loop that settles."""

import numpy as np

from factr_franka.impedance import JointImpedanceLaw
from factr_franka.limits import PANDA
from factr_franka.rate_limiter import MotionState, limit_rate

K = np.array([600.0, 600, 600, 600, 250, 150, 50])
D = np.array([50.0, 50, 50, 50, 30, 25, 15])


def test_spring_damper_terms():
    law = JointImpedanceLaw(K, D, PANDA)
    ref = MotionState(np.full(7, 0.1), np.full(7, 0.2), np.zeros(7))
    q, dq = np.zeros(7), np.full(7, 0.5)
    np.testing.assert_allclose(law.raw(ref, q, dq), K * 0.1 + D * (0.2 - 0.5))
    np.testing.assert_allclose(law.raw(ref, q, dq, coriolis=np.ones(7)), K * 0.1 + D * -0.3 + 1)


def test_torque_is_rate_limited_then_saturated():
    law = JointImpedanceLaw(K, D, PANDA)
    ref = MotionState.at_rest(np.full(7, 1.0))
    first = law(ref, np.zeros(7), np.zeros(7), 0.001)
    np.testing.assert_allclose(first, np.ones(7))  # 1000 N·m/s × 1 ms
    for _ in range(200):
        tau = law(ref, np.zeros(7), np.zeros(7), 0.001)
    np.testing.assert_allclose(tau, np.minimum(K * 1.0, PANDA.tau_max))


def test_closed_loop_on_decoupled_inertias_tracks_a_step():
    """Unit inertias per joint (a Panda link's order of magnitude), integrated at 1 kHz."""
    inertia = np.array([0.6, 0.6, 0.4, 0.3, 0.1, 0.08, 0.02])
    limits = PANDA.scaled(0.9, 0.5, 0.2)
    law = JointImpedanceLaw(K, D, limits)
    q, dq = np.zeros(7) + [0, 0, 0, -1.5, 0, 1.5, 0], np.zeros(7)
    goal = q + 0.3
    ref = MotionState.at_rest(q)
    peak_tau = np.zeros(7)
    for _ in range(3000):
        ref = limit_rate(limits, goal, ref, 0.001)
        tau = law(ref, q, dq, 0.001)
        peak_tau = np.maximum(peak_tau, np.abs(tau))
        dq = dq + tau / inertia * 0.001
        q = q + dq * 0.001
    np.testing.assert_allclose(q, goal, atol=2e-3)
    assert np.all(peak_tau <= PANDA.tau_max + 1e-9)
