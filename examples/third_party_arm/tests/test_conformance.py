"""The toy arm keeps factr's follower contract, checked by the shipped conformance suite."""

import numpy as np

from factr_api.testing.conformance import FollowerConformance, LeaderConformance, RegistrationConformance
from factr_toy_arm import plugin
from factr_toy_arm.arm import ToyArm
from factr_toy_arm.leader import ToyLeader


class TestToyArmContract(FollowerConformance):
    def make(self):
        return ToyArm(ToyArm.Config())


class TestToyArmRegistration(RegistrationConformance):
    plugin_module = plugin
    expected = {("follower", "toy_arm"), ("leader", "toy_leader")}


def test_wall_pushes_back_with_configured_stiffness():
    arm = ToyArm(ToyArm.Config(wall_angle=0.5, wall_stiffness=100.0))
    arm.connect()
    for _ in range(400):
        arm.command([1.0, 0.0])
        arm.advance(0.005)
    state = arm.read()
    # servo and wall springs in series: penetration = 0.5 * 100 / (100 + 100) = 0.25 rad
    assert abs(state.q[0] - 0.75) < 1e-3
    np.testing.assert_allclose(state.tau_ext, [-25.0, 0.0], atol=0.1)


class TestToyLeaderContract(LeaderConformance):
    def make(self):
        return ToyLeader(ToyLeader.Config())


def test_leader_torque_pushes_against_the_hand():
    """With a constant opposing torque the hand settles where its spring balances it: q = -tau / k."""
    leader = ToyLeader(ToyLeader.Config(sweep_amplitude=0.0, hand_stiffness=20.0))
    leader.connect()
    for _ in range(3000):
        leader.write_torque([-2.0, 0.0])
        leader.advance(0.002)
    np.testing.assert_allclose(leader.read().q, [-0.1, 0.0], atol=1e-3)
