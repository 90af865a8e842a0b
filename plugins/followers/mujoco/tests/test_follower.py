"""The MuJoCo follower as a torque-sensing cobot: contract, impedance, contact torque, limits."""

import mujoco
import numpy as np
import pytest
from mujoco_helpers import EXACT, arm_contacts, follower, follower_holding_a_can, q_for, settle

from factr_api.errors import ConfigError
from factr_api.testing.conformance import FollowerConformance, RegistrationConformance
from factr_mujoco import plugin
from factr_mujoco.configs import MujocoFollowerConfig, TauExtSensorConfig
from factr_mujoco.follower import MujocoFollower


class TestPandaContract(FollowerConformance):
    def make(self):
        return MujocoFollower(MujocoFollowerConfig(arm="panda"))


class TestIiwaContract(FollowerConformance):
    def make(self):
        return MujocoFollower(MujocoFollowerConfig(arm="iiwa14"))


class TestRegistration(RegistrationConformance):
    plugin_module = plugin
    expected = {("follower", "mujoco"), ("camera", "mujoco"), ("task", "pivot"), ("task", "box_lift")}


def test_panda_limits_are_franka_datasheet_values():
    f = follower("panda")
    np.testing.assert_allclose(f.torque_limits, [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_allclose(f.velocity_limits, [2.175] * 4 + [2.61] * 3)
    assert f.world.model.body_subtreemass[f.world.model.body("arm0/panda_link1").id] > 15.0  # real inertias


@pytest.mark.parametrize("arm", ["panda", "iiwa14"])
def test_impedance_holds_a_pose_within_a_millimetre(arm):
    f = follower(arm)
    q = q_for(f, [0.5, 0.15, 0.3], yaw=0.4)
    f.world.arm(0).set_q(q)  # an off-home, gravity-loaded pose
    f.command(q)
    h = f.world.arm(0)
    start = f.world.data.site_xpos[h.tcp_site].copy()
    worst = 0.0
    for _ in range(20):
        f.advance(0.1)
        worst = max(worst, np.linalg.norm(f.world.data.site_xpos[h.tcp_site] - start))
    assert worst < 1e-3


@pytest.mark.parametrize("arm", ["panda", "iiwa14"])
def test_pressing_on_the_table_gives_jt_f(arm):
    f = follower(arm, tau_ext=EXACT)
    f.command(q_for(f, [0.45, 0.0, -0.01]), gripper=1.0)  # 1 cm below the table top: the fingers press on it
    settle(f.world, 2.0)
    h = f.world.arm(0)
    force, point = arm_contacts(f.world, h)
    assert force[2] > 10.0  # the table pushes up on the fingers
    m, d = f.world.model, f.world.data
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jacp, jacr, point, h.hand_body)
    expected = jacp[:, h.dofs].T @ force
    tau = f.read().tau_ext
    assert np.linalg.norm(tau - expected) < 0.05 * np.linalg.norm(expected)
    # and at rest the motors balance it: applied torque - gravity/bias = -tau_ext (an independent check)
    mujoco.mj_forward(m, d)
    motor = d.ctrl[h.actuators] - d.qfrc_bias[h.dofs]
    np.testing.assert_allclose(motor, -tau, atol=0.05 * np.abs(tau).max())


def test_free_motion_reads_only_sensor_noise():
    cfg = TauExtSensorConfig(bias=[0.3, -0.2, 0.1, 0.0, 0.05, -0.05, 0.02], noise_std=0.05, lowpass_hz=50.0)
    f = follower("panda", tau_ext=cfg)
    target = f.read().q + np.array([0.4, -0.3, 0.3, 0.4, 0.5, -0.4, 0.6])
    readings = []
    for _ in range(150):
        f.command(target)
        f.advance(0.01)
        readings.append(f.read().tau_ext - np.array(cfg.bias))
        assert np.all(f.world.arm(0).tau_contact == 0.0)  # no contact at all while moving in free space
    assert np.max(np.abs(f.read().q - target)) < 0.02  # it really moved
    readings = np.array(readings)
    assert np.all(np.abs(readings) < 5 * cfg.noise_std)
    assert readings.std() > 0.1 * cfg.noise_std  # the noise is there, filtered


def test_sensor_model_is_deterministic_for_a_seed():
    runs = []
    for _ in range(2):
        f = follower("panda")
        f.world.reset(seed=3)
        settle(f.world, 0.2)
        runs.append(f.read().tau_ext)
    np.testing.assert_array_equal(runs[0], runs[1])
    f = follower("panda")
    f.world.reset(seed=4)
    settle(f.world, 0.2)
    assert not np.allclose(f.read().tau_ext, runs[0])


def test_torque_and_velocity_limits_are_honoured():
    f = follower("panda")
    h = f.world.arm(0)
    target = f.read().q.copy()
    target[0] += 2.5  # a big jump
    peak_v, peak_tau = np.zeros(7), np.zeros(7)
    for _ in range(600):
        f.command(target)
        f.world.step()
        peak_v = np.maximum(peak_v, np.abs(h.dq()))
        peak_tau = np.maximum(peak_tau, np.abs(f.world.data.ctrl[h.actuators]))
    assert np.all(peak_tau <= f.torque_limits + 1e-9)
    assert np.all(peak_v <= 1.05 * f.velocity_limits)
    assert peak_v[0] > 0.8 * f.velocity_limits[0]  # it moved as fast as allowed, no faster


def test_gripper_reports_position_and_current_from_effort():
    f = follower_holding_a_can()
    f.advance(0.2)
    open_state = f.read()
    assert open_state.gripper < 0.05 and open_state.gripper_current == pytest.approx(0.0, abs=1e-3)
    f.command(f.read().q, gripper=1.0)
    f.advance(1.0)
    s = f.read()
    # stopped by the 4 cm can: half closed, squeezing at the finger force limit (35 N) -> 0.02 A/N * 35 N
    assert s.gripper == pytest.approx(0.5, abs=0.05)
    assert s.gripper_current == pytest.approx(0.02 * 35.0, rel=0.02)
    assert f.world.contact_force_between("object", f.world.arm(0)) > 50.0  # both fingers press the can
    # fingers closing on nothing meet: little effort, little current
    empty = follower()
    empty.command(empty.read().q, gripper=1.0)
    empty.advance(1.0)
    assert empty.read().gripper > 0.95 and empty.read().gripper_current < 0.1 * s.gripper_current


def test_bimanual_arms_share_one_world():
    from factr_api.interfaces import BuildContext

    ctx = BuildContext(seed=1)
    arms = []
    for i in range(2):
        ctx.arm_index = i
        arms.append(MujocoFollower.from_config(MujocoFollowerConfig(arm="panda"), ctx))
    assert arms[0].sim_world is arms[1].sim_world and arms[0].world.n_arms == 2
    arms[0].connect()
    arms[1].command(arms[1].read().q + 0.1)
    arms[0].world.advance(1.0)  # one world step moves both arms
    assert np.allclose(arms[1].read().q, arms[0].read().q + 0.1, atol=0.01)
    assert arms[0].read().t == arms[1].read().t == pytest.approx(1.0)


def test_bad_arm_name_and_mismatched_rates_are_config_errors():
    import pydantic

    with pytest.raises(pydantic.ValidationError, match="panda"):
        MujocoFollowerConfig(arm="ur5")
    with pytest.raises(pydantic.ValidationError, match="7 values"):
        MujocoFollowerConfig(stiffness=[1.0, 2.0])
    from factr_api.interfaces import BuildContext

    ctx = BuildContext()
    MujocoFollower.from_config(MujocoFollowerConfig(), ctx)
    ctx.arm_index = 1
    with pytest.raises(ConfigError, match="arms.1.follower.physics_dt"):
        MujocoFollower.from_config(MujocoFollowerConfig(physics_dt=0.001, control_hz=1000), ctx)


def test_joint_limit_forces_are_not_external_torque():
    f = follower("panda", tau_ext=EXACT)
    h = f.world.arm(0)
    q = f.read().q
    q[3] = f.joint_upper[3] + 0.02  # elbow pushed past its limit: the limit constraint pushes back
    h.set_q(q)
    settle(f.world, 0.02)
    limit = f.world.data.qfrc_constraint[h.dofs]
    assert abs(limit[3]) > 1.0 and f.world.data.ncon == 0
    np.testing.assert_array_equal(f.read().tau_ext, np.zeros(7))


def test_vectorised_contact_torque_equals_the_per_contact_sum():
    from factr_mujoco.sensing import contact_joint_torques, contact_joint_torques_by_contact

    f = follower("panda", tau_ext=EXACT)
    f.command(q_for(f, [0.45, 0.05, -0.01], yaw=0.3), gripper=1.0)
    settle(f.world, 1.0)
    w = f.world
    fast = contact_joint_torques(w.model, w.data, w._arm_dofs)[0]
    slow = contact_joint_torques_by_contact(w.model, w.data, w._body_arm, w._arm_dofs)[0]
    assert np.abs(slow).max() > 5.0
    np.testing.assert_allclose(fast, slow, atol=1e-9)


def test_control_rate_must_fit_the_physics_step():
    import pydantic

    with pytest.raises(pydantic.ValidationError, match="control_hz 1000"):
        MujocoFollowerConfig(physics_dt=0.002, control_hz=1000)
    cfg = MujocoFollowerConfig(physics_dt=0.001, control_hz=500)  # control every second step
    f = MujocoFollower(cfg)
    f.connect()
    assert f.world.control_every == 2 and f.world.arm(0).controller.dt == pytest.approx(0.002)
