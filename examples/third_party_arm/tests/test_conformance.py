"""The toy arm keeps factr's follower contract, checked by the shipped conformance suite."""

import numpy as np

from factr_api.testing.conformance import FollowerConformance, RegistrationConformance
from factr_toy_arm import plugin
from factr_toy_arm.arm import ToyArm


class TestToyArmContract(FollowerConformance):
    def make(self):
        return ToyArm(ToyArm.Config())


class TestToyArmRegistration(RegistrationConformance):
    plugin_module = plugin
    expected = {("follower", "toy_arm")}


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
