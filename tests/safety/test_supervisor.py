"""ArmSupervisor guards in isolation: limits, step clamp, gating, staleness, fade, NaN, saturation, e-stop."""

from __future__ import annotations

import numpy as np
import pytest

from factr_api.config.sections.teleop import SafetyConfig
from factr_api.safety import ArmSupervisor, SoftEStop, TripLog
from factr_api.types import LeaderState

DT = 0.002


def _sup(**cfg):
    log = TripLog()
    sup = ArmSupervisor("a", SafetyConfig(**cfg), DT, lower=[-1, -1], upper=[1, 1], velocity_limits=[2, 2],
                        torque_limits=[3, 1], gripper_torque_limit=0.5, log=log)
    sup.start(0.0, np.zeros(2))
    return sup, log


def _leader(t, q):
    return LeaderState(t=t, q=np.asarray(q, float), dq=np.zeros(2))


def test_targets_are_rate_limited_and_clamped_to_joint_limits():
    sup, log = _sup(max_joint_step=0.05)
    t, prev, steps = 0.0, np.zeros(2), []
    q = np.array([0.1, -0.1])  # within the start-up threshold: streams at once
    for _ in range(400):
        out = sup.follower_target(t, _leader(t, q))
        steps.append(float(np.max(np.abs(out - prev))))
        prev, t = out, t + DT
        q = np.minimum(q + 0.01, 1.5)  # 5 rad/s: faster than the 2 rad/s limit, and past the +1 rad limit
    assert sup.mode == "streaming"
    assert max(steps) <= 2 * DT + 1e-12  # never more than 2 rad/s * dt per tick
    assert out[0] == pytest.approx(1.0)  # ends on the joint limit, not at the 1.5 rad request
    assert {"velocity_clamp", "joint_limit"} <= log.guards()


def test_startup_gate_aligns_slowly_then_streams():
    sup, log = _sup(startup_threshold=0.2, startup_speed=0.3)
    t, q = 0.0, [0.8, 0.0]
    first = sup.follower_target(t, _leader(t, q))
    assert sup.mode == "aligning" and log.trips[0].guard == "startup_gate"
    assert first[0] == pytest.approx(0.3 * DT)
    for _ in range(int(3.0 / DT)):
        t += DT
        sup.follower_target(t, _leader(t, q))
    assert sup.mode == "streaming" and sup.target[0] == pytest.approx(0.8)


def test_stale_and_nonfinite_leader_hold_once():
    sup, log = _sup(stale_leader_s=0.05)
    sup.follower_target(0.0, _leader(0.0, [0.0, 0.0]))
    assert sup.follower_target(0.1, _leader(0.0, [0.0, 0.0])) is None
    assert sup.take_hold_request() and not sup.take_hold_request()
    assert sup.follower_target(0.2, _leader(0.2, [np.nan, 0.0])) is None
    assert {"stale_leader", "nonfinite_leader"} <= log.guards()
    assert sup.follower_target(0.3, _leader(0.3, [0.01, 0.0])) is not None and sup.mode == "streaming"


def test_feedback_fades_on_stale_follower_and_torque_is_guarded():
    sup, log = _sup(fade_s=0.1, stale_follower_s=0.05)
    sup.follower_target(0.0, _leader(0.0, [0.0, 0.0]))
    base, fb = np.array([0.5, 0.2]), np.array([1.0, 0.0])
    for _ in range(100):  # fade in
        tau, _ = sup.leader_torque(0.0, base, fb, 0.0, follower_age=0.0)
    np.testing.assert_allclose(tau, base + fb)
    scales = []
    for i in range(60):
        tau, _ = sup.leader_torque(0.0, base, fb, 0.0, follower_age=0.06)
        scales.append(sup.feedback_scale)
    assert scales[0] == pytest.approx(1 - DT / 0.1) and scales[-1] == 0.0 and np.all(np.diff(scales) <= 0)
    np.testing.assert_allclose(tau, base)  # gravity and the other non-feedback terms stay on
    tau, grip = sup.leader_torque(0.0, np.array([np.inf, 0.0]), fb, 0.0, follower_age=0.0)
    assert np.all(tau == 0) and grip == 0.0
    tau, grip = sup.leader_torque(0.0, np.array([10.0, -10.0]), np.zeros(2), 0.0, follower_age=0.0)
    np.testing.assert_allclose(tau, [3.0, -1.0])
    assert {"stale_follower", "nonfinite_torque", "torque_saturated"} <= log.guards()


def test_estop_zeroes_torque_and_holds():
    sup, log = _sup()
    sup.follower_target(0.0, _leader(0.0, [0.0, 0.0]))
    sup.estop(1.0, "key e-stop")
    assert sup.follower_target(1.0, _leader(1.0, [0.0, 0.0])) is None and sup.take_hold_request()
    tau, _ = sup.leader_torque(1.0, np.ones(2), np.ones(2), 0.3, follower_age=0.0)
    assert np.all(tau == 0)
    assert log.trips[-1].guard == "estop" and "key e-stop" in log.trips[-1].detail


def test_soft_estop_from_keys_and_bad_signal_name():
    from factr_api.errors import ConfigError
    from factr_api.runtime.controls import KeyboardControls

    stop = SoftEStop()
    keys = KeyboardControls(stop)
    keys.handle("n")
    keys.handle("\x1b[D")
    assert keys.take("next") and keys.take("rerecord") and not keys.take("next")
    keys.handle(" ")
    assert stop.triggered and stop.reason == "key e-stop"
    with pytest.raises(ConfigError, match="teleop.safety.estop_signal"):
        SoftEStop().install_signal("SIGNOPE")
