"""The closed bilateral loop with the real runtime and the MuJoCo Panda follower: the operator's hand drives the
sim leader down until the follower presses the table; the follower's tau_ext returns through force_feedback and
the hand feels it, so the operator presses the table less hard and the leader stays near the follower."""

import numpy as np
import pytest

pytest.importorskip("factr_mujoco")

from factr_api.config import load_job  # noqa: E402
from factr_api.plugins import make_plugin_manager  # noqa: E402
from factr_api.runtime.setup import make_session  # noqa: E402

HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
CONFIG = """
job: teleop
arms:
  - name: arm
    leader: {type: sim, mode: dynamic}
    follower: {type: mujoco, arm: panda}
    torque_terms: %s
teleop: {rate_hz: 500, live: false, safety: {estop_signal: null}}
"""
MU_F = 0.3


def _press_the_table(tmp_path, terms: str):
    path = tmp_path / "press.yaml"
    path.write_text(CONFIG % terms)
    registry = make_plugin_manager().registry
    session = make_session(load_job(path, registry), registry)
    leader = session.rig.arms[0].leader

    def operator(t):
        # Over 3 s the hand swings the shoulder and elbow down; the Panda's hand meets the table half-way.
        a = min(1.0, t / 3.0)
        q = HOME.copy()
        q[1] += 1.7 * a
        q[3] += 0.4 * a
        q[5] += 0.5 * a
        leader.set_operator_target(q)

    session.operator = operator
    log = []
    session.observers.append(lambda s: log.append(
        (s.arm_ticks[0].follower.tau_ext[1], leader.hand_torque[1], leader.read().q[1], s.arm_ticks[0].follower.q[1])))
    try:
        session.connect()
        assert session.run(duration_s=4.5) == "duration"
    finally:
        session.rig.close()
    tau_ext, hand, q_leader, q_follower = np.array(log[-250:]).mean(axis=0)  # the last 0.5 s, at rest
    return tau_ext, hand, q_leader - q_follower


def test_operator_feels_the_table_through_force_feedback(tmp_path):
    free_tau, free_hand, free_gap = _press_the_table(tmp_path, "[{type: gravity}]")
    ff_tau, ff_hand, ff_gap = _press_the_table(tmp_path, f"[{{type: gravity}}, {{type: force_feedback, mu_f: {MU_F}}}]")
    # Without feedback the follower presses the table hard and the hand feels nothing.
    assert free_tau < -20.0 and abs(free_hand) < 0.05
    # With it, the hand holds exactly the relayed torque, mu_f * (3 N·m / 87 N·m) * tau_ext, against the push ...
    assert ff_hand == pytest.approx(-MU_F * (3.0 / 87.0) * ff_tau, abs=0.05) and ff_hand > 0.2
    # ... so the operator presses less hard and the leader stays closer to where the follower is.
    assert abs(ff_tau) < 0.7 * abs(free_tau)
    assert abs(ff_gap) < 0.7 * abs(free_gap)
