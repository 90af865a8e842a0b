"""The leader model: the shipped URDF, its masses and limits, and pinocchio and MuJoCo agreeing on it."""

import numpy as np
import pytest

from factr_api.errors import ConfigError
from factr_leader.model.dynamics import PinocchioDynamics
from factr_leader.model.urdf_builder import URDF_PATH, build_urdf
from factr_leader.servos import XC330_T288_T, XM430_W210_T
from factr_leader.sim.leader import SimLeader


@pytest.fixture(scope="module")
def dyn():
    return PinocchioDynamics()


def test_shipped_urdf_is_what_the_builder_writes():
    assert URDF_PATH.read_text() == build_urdf(), "run python -m factr_leader.model.urdf_builder"


def test_moving_mass_and_servo_torque_limits(dyn):
    # ~0.45 kg of PLA and servos move (the paper's leader); joints 2 and 4 are XM430-W210-T, the rest XC330-T288-T
    assert 0.40 < dyn.total_mass() < 0.50
    expected = [XC330_T288_T.stall_torque_nm] * 7
    expected[1] = expected[3] = XM430_W210_T.stall_torque_nm
    np.testing.assert_allclose(dyn.torque_limits, expected)
    assert dyn.gripper_torque_limit == pytest.approx(XC330_T288_T.stall_torque_nm)
    assert dyn.dof == 7 and dyn.joint_names == [f"joint{i}" for i in range(1, 8)]


def test_kinematics_are_the_panda_scaled_by_one_half(dyn):
    # Panda at zero pose: flange at x = 0.088, z = 0.333 + 0.316 + 0.384 - 0.107 = 0.926 m; half of that here
    p, _ = dyn.ee_pose(np.zeros(7))
    np.testing.assert_allclose(p, 0.5 * np.array([0.088, 0.0, 0.926]), atol=1e-9)


def test_jacobian_matches_finite_differences(dyn):
    rng = np.random.default_rng(1)
    q = rng.uniform(-1, 1, 7)
    jac = dyn.jacobian(q)
    eps = 1e-6
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = eps
        p1, _ = dyn.ee_pose(q + dq)
        p0, _ = dyn.ee_pose(q - dq)
        np.testing.assert_allclose(jac[:3, i], (p1 - p0) / (2 * eps), atol=1e-6)


def test_mujoco_and_pinocchio_see_the_same_gravity():
    leader = SimLeader(SimLeader.Config())
    import mujoco

    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-2, 2, 7)
        leader.reset_to(q)
        mujoco.mj_forward(leader.model, leader.data)
        np.testing.assert_allclose(leader.data.qfrc_bias[leader.idx.dof], leader.dynamics.gravity(q), atol=1e-9)


def test_missing_user_urdf_is_a_config_error():
    with pytest.raises(ConfigError, match="does not exist"):
        PinocchioDynamics("/nonexistent/leader.urdf")


def test_user_urdf_with_too_few_joints_is_a_config_error(tmp_path):
    text = build_urdf()
    cut = text.index('  <joint name="joint7"')
    end = text.index('  <joint name="ee_joint"')
    bad = tmp_path / "six.urdf"
    bad.write_text(text[:cut] + text[end:].replace('<parent link="link7"/>', '<parent link="link6"/>'))
    with pytest.raises(ConfigError, match="7 arm joints"):
        PinocchioDynamics(str(bad))


def test_user_urdf_works_when_it_has_the_same_joint_order(tmp_path):
    # A user's own leader: same joints, heavier links -> more gravity torque, same kinematics.
    text = build_urdf().replace('<mass value="0.117"/>', '<mass value="0.5"/>')
    own = tmp_path / "mine.urdf"
    own.write_text(text)
    q = np.array([0.0, 1.2, 0.0, -0.5, 0.0, 1.0, 0.0])
    mine, ref = PinocchioDynamics(str(own)), PinocchioDynamics()
    assert abs(mine.gravity(q)[1]) > abs(ref.gravity(q)[1]) + 0.1
    np.testing.assert_allclose(mine.jacobian(q), ref.jacobian(q), atol=1e-12)
