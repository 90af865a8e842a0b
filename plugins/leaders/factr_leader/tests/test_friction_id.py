"""Friction identification recovers the simulated leader's known servo friction, and its result drives the
friction term."""

import numpy as np

from factr_leader.friction_id import identify_friction
from factr_leader.sim.leader import SimLeader
from factr_leader.terms.friction import FrictionTerm

FRICTION = [0.03, 0.05, 0.02, 0.06, 0.025, 0.02, 0.015]  # N·m, MuJoCo dry friction per joint
DAMPING = [0.02, 0.04, 0.015, 0.05, 0.01, 0.012, 0.01]  # N·m·s/rad, viscous


def test_identifies_known_coulomb_viscous_and_static_friction():
    leader = SimLeader(SimLeader.Config(hand={"mode": "off"}, joint_friction=FRICTION, joint_damping=DAMPING))
    leader.connect()
    joints = [1, 5]  # an XM430 shoulder joint and an XC330 wrist joint
    est = identify_friction(leader, joints=joints)
    assert est.identified == joints
    for j in joints:
        assert abs(est.mu_c[j] - FRICTION[j]) < 0.1 * FRICTION[j], (j, est.mu_c[j])
        assert abs(est.mu_v[j] - DAMPING[j]) < 0.1 * DAMPING[j], (j, est.mu_v[j])
        # MuJoCo's dry friction has one level: breakaway = Coulomb; the ramp detects it a little late
        assert FRICTION[j] * 0.95 < est.mu_s[j] < FRICTION[j] * 1.25, (j, est.mu_s[j])
    others = [j for j in range(7) if j not in joints]
    assert np.all(est.mu_c[others] == 0)
    assert not leader.torque_enabled  # torque off when done
    cfg = FrictionTerm.Config(**est.friction_config())
    assert cfg.mu_c[1] == est.mu_c[1].round(5)
