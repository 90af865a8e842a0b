"""The `franka` follower against franky-sim: a simulated robot that speaks the real FCI protocol on 127.0.0.1.

pylibfranka (libfranka 0.21.3 inside) connects over TCP/UDP exactly as to a real control box; the follower's
1 kHz control process streams torques; the tests read back what the simulated robot reports.
"""

import time

import numpy as np
import pytest

from factr_api.errors import DeviceError

from factr_api.testing.conformance import FollowerConformance

HOST = "127.0.0.1"  # loopback only, as in conftest.py

from conftest_helpers import HOST, make_follower  # noqa: E402


def fr3_gravity_with_hand(q):
    """Gravity torque of franky-sim's FR3 + its 0.73 kg end effector, from the robot's own URDF (pinocchio)."""
    import franky_sim
    import pinocchio as pin

    model = pin.buildModelFromXML(franky_sim.FR3_URDF)
    p = franky_sim.RobotParameters()
    com = np.array(p.ee_com) + np.array([0.0, 0.0, 0.107])  # flange is 0.107 m along link 7's z axis
    model.appendBodyToJoint(7, pin.Inertia(p.ee_mass, com, np.diag([0.001, 0.0025, 0.0017])), pin.SE3.Identity())
    return pin.computeGeneralizedGravity(model, model.createData(), np.asarray(q))


class TestFrankaContract(FollowerConformance):
    @pytest.fixture(autouse=True)
    def _server(self, shared_sim_server):
        self.server = shared_sim_server

    def make(self):
        return make_follower()


def test_reads_state_and_external_torque(shared_sim_server):
    with make_follower() as arm:
        arm.connect()
        time.sleep(0.3)
        state = arm.read()
        assert state.t > 0 and abs(time.monotonic() - state.t) < 1.0
        # (earlier tests on this shared server may have left the arm a little off its home pose)
        np.testing.assert_allclose(state.q, [0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785], atol=0.2)
        # franky-sim reports the joint torque it measures as tau_ext_hat_filtered; holding still, that is the
        # gravity load of arm + hand: joint 2 carries about -30 N·m, joint 4 about +22 N·m.
        np.testing.assert_allclose(state.tau_ext, fr3_gravity_with_hand(state.q), atol=1.0)
        assert state.tau_ext[1] < -25 and state.tau_ext[3] > 18
        assert arm.control_ticks > 50  # the 1 kHz loop really runs


def test_streams_a_trajectory_and_tracks_it(shared_sim_server):
    with make_follower() as arm:
        arm.connect()
        q0 = arm.read().q
        amplitude = np.array([0.3, 0.2, 0.0, 0.2, 0.3, 0.3, 0.3])
        reached, start = np.zeros(7), time.monotonic()
        while (elapsed := time.monotonic() - start) < 2.0:  # a 500 Hz leader stream, out and back
            target = q0 + amplitude * np.sin(np.pi * elapsed / 2.0)
            sent = arm.command(target)
            np.testing.assert_allclose(sent.q, target)
            reached = np.maximum(reached, np.abs(arm.read().q - q0))
            time.sleep(0.002)
        for _ in range(500):  # then the leader rests at the start
            arm.command(q0)
            time.sleep(0.004)
        final = arm.read()
        ticks = arm.control_ticks
    assert ticks > 300
    # the arm really went out (most of the amplitude, never far past it) and came back
    moving = amplitude > 0
    assert np.all(reached[moving] > 0.6 * amplitude[moving]), reached
    assert np.all(reached < amplitude + 0.1), reached
    np.testing.assert_allclose(final.q, q0, atol=0.02)


def test_joint_position_mode_uses_the_internal_impedance(shared_sim_server):
    with make_follower(control_mode="position") as arm:
        arm.connect()
        q0 = arm.read().q
        target = q0 + np.array([0.1, -0.1, 0.0, 0.1, 0.0, 0.1, 0.2])
        for _ in range(400):
            arm.command(target)
            time.sleep(0.005)
        np.testing.assert_allclose(arm.read().q, target, atol=0.02)
        np.testing.assert_allclose(arm.commanded_torque, np.zeros(7))  # the robot closes the loop itself


def test_hold_brakes_to_where_the_reference_is(shared_sim_server):
    with make_follower() as arm:
        arm.connect()
        q0 = arm.read().q
        for _ in range(50):
            arm.command(q0 + 1.0)  # far away: the reference ramps toward it
            time.sleep(0.004)
        arm.hold()
        time.sleep(0.8)
        held = arm.reference
        time.sleep(0.4)
        np.testing.assert_allclose(arm.reference, held, atol=1e-9)  # the reference stopped
        assert np.all(np.abs(held - q0) < 0.9)  # and it stopped well short of the far target
        assert np.abs(arm.read().dq).max() < 0.2


def test_realtime_enforced_without_an_rt_kernel_is_explained(shared_sim_server):
    import platform

    if "PREEMPT_RT" in platform.version():
        pytest.skip("this machine has a real-time kernel")
    with pytest.raises(DeviceError, match="realtime: ignore"):
        make_follower(realtime="enforce").connect()


def test_franka_hand_opens_and_grasps_through_the_follower(shared_sim_server):
    from factr_franka.config import FrankaHandConfig

    with make_follower(gripper=FrankaHandConfig(speed=0.1)) as arm:
        arm.connect()
        assert arm.has_gripper
        q = arm.read().q

        def settle(x, seconds=4.0):
            deadline = time.monotonic() + seconds
            state = arm.read()
            while time.monotonic() < deadline:
                arm.command(q, gripper=x)
                time.sleep(0.02)
                state = arm.read()
            return state

        opened = settle(0.0)
        assert opened.gripper is not None and opened.gripper < 0.1  # fingers at max width
        assert opened.gripper_current is None  # the Franka Hand has no current sensor
        closed = settle(1.0)
        assert closed.gripper > 0.9
        reopened = settle(0.0)
        assert reopened.gripper < 0.1
