"""The reference generator's math: limits hold, steps arrive without overshoot, streams are interpolated."""

import numpy as np
import pytest

from factr_franka.limits import FR3, PANDA
from factr_franka.rate_limiter import MotionState, TargetInterpolator, limit_rate, limit_torque_rate

DT = 0.001
HOME = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.785])


def _run(limits, targets, start=HOME, ticks=None, velocities=None):
    """Feed `targets(k)` for `ticks` ticks; return positions, velocities, accelerations, jerks."""
    s = MotionState.at_rest(start)
    qs, vs, accs = [], [], []
    for k in range(ticks):
        s = limit_rate(limits, targets(k), s, DT, None if velocities is None else velocities(k))
        qs.append(s.q)
        vs.append(s.dq)
        accs.append(s.ddq)
    accs = np.array(accs)
    jerks = np.diff(np.vstack([np.zeros(7), accs]), axis=0) / DT
    return np.array(qs), np.array(vs), accs, jerks


def _assert_within(limits, vs, accs, jerks, slack=1e-6):
    assert np.all(np.abs(vs) <= limits.dq_max * (1 + slack)), (np.abs(vs).max(0) / limits.dq_max)
    assert np.all(np.abs(accs) <= limits.ddq_max * (1 + slack)), (np.abs(accs).max(0) / limits.ddq_max)
    assert np.all(np.abs(jerks) <= limits.dddq_max * (1 + slack)), (np.abs(jerks).max(0) / limits.dddq_max)


@pytest.mark.parametrize("base", [PANDA, FR3])
def test_large_step_respects_every_limit_and_does_not_overshoot(base):
    limits = base.scaled(0.9, 0.5, 0.2)
    target = np.clip(HOME + np.array([2.5, -0.5, 0.3, 0.2, -1.0, 0.5, 0.01]), base.q_min, base.q_max)
    qs, vs, accs, jerks = _run(limits, lambda k: target, ticks=6000)
    _assert_within(limits, vs, accs, jerks)
    progress = (qs - HOME) / (target - HOME)
    assert progress.max() <= 1.0 + 1e-9  # never past the target
    np.testing.assert_allclose(qs[-1], target, atol=1e-9)
    # the fastest-moving joint really uses the velocity limit (the limiter is not just slow)
    assert np.abs(vs[:, 0]).max() > 0.95 * limits.dq_max[0]


def test_random_retargeting_keeps_limits():
    limits = PANDA.scaled(1.0, 1.0, 1.0)
    rng = np.random.default_rng(0)
    targets = [np.clip(HOME + rng.uniform(-1, 1, 7), PANDA.q_min, PANDA.q_max) for _ in range(60)]
    qs, vs, accs, jerks = _run(limits, lambda k: targets[k // 137], ticks=60 * 137)
    _assert_within(limits, vs, accs, jerks)
    assert np.all(qs >= PANDA.q_min) and np.all(qs <= PANDA.q_max)


def test_smooth_moving_target_is_followed_closely_with_its_velocity():
    limits = PANDA.scaled(0.9, 0.5, 0.2)
    w = 2 * np.pi * 0.3
    path = lambda k: HOME + 0.2 * np.sin(w * k * DT)  # noqa: E731 - peak 0.38 rad/s
    speed = lambda k: np.full(7, 0.2 * w * np.cos(w * k * DT))  # noqa: E731
    qs, vs, accs, jerks = _run(limits, path, ticks=3000, velocities=speed)
    errors = np.abs(qs[500:] - np.array([path(k) for k in range(500, 3000)]))
    assert errors.max() < 1e-3
    _assert_within(limits, vs, accs, jerks)
    # without the target's velocity the same limiter trails by about a braking distance
    lagging, *_ = _run(limits, path, ticks=3000)
    assert np.abs(lagging[500:] - np.array([path(k) for k in range(500, 3000)])).max() > 5e-3


def test_torque_rate_limit_and_saturation():
    last = np.zeros(7)
    out = limit_torque_rate(np.array([100.0, -100.0, 0.5, 0, 0, 0, 0]), last, PANDA, DT)
    np.testing.assert_allclose(out[:3], [1.0, -1.0, 0.5])  # 1000 N·m/s over 1 ms
    out = limit_torque_rate(np.full(7, 500.0), PANDA.tau_max, PANDA, DT)
    np.testing.assert_allclose(out, PANDA.tau_max)


def test_interpolator_turns_a_staircase_into_a_ramp():
    interp = TargetInterpolator(np.zeros(7), t0=0.0)
    for i in range(1, 6):  # targets every 2 ms, each 0.01 rad further
        interp.push(np.full(7, 0.01 * i), t=0.002 * i)
    assert interp.period == pytest.approx(0.002)
    # halfway through the newest segment it is halfway between the last two targets
    np.testing.assert_allclose(interp.sample(0.011), np.full(7, 0.045), atol=1e-12)
    np.testing.assert_allclose(interp.velocity(0.011), np.full(7, 5.0))  # 0.01 rad per 2 ms
    np.testing.assert_allclose(interp.sample(1.0), np.full(7, 0.05))  # then it holds
    np.testing.assert_allclose(interp.velocity(1.0), np.zeros(7))


def test_interpolator_is_continuous_when_a_target_arrives_early():
    interp = TargetInterpolator(np.zeros(1), t0=0.0)
    interp.push(np.array([0.0]), 0.0)
    interp.push(np.array([1.0]), 0.010)
    interp.push(np.array([2.0]), 0.020)  # period now 10 ms
    before = interp.sample(0.025)
    interp.push(np.array([5.0]), 0.025)  # early and far
    np.testing.assert_allclose(interp.sample(0.025), before)


def test_long_pauses_do_not_stretch_segments():
    interp = TargetInterpolator(np.zeros(1), t0=0.0, max_period=0.1)
    interp.push(np.array([0.0]), 0.0)
    interp.push(np.array([1.0]), 30.0)  # operator paused for 30 s
    assert interp.period <= 0.1


def test_control_loop_pipeline_on_a_500hz_stream_with_a_far_first_target():
    """Interpolator + limiter as the 1 kHz loop runs them: a leader that starts 0.8 rad away, then streams."""
    limits = PANDA.scaled(0.9, 0.5, 0.2)
    interp = TargetInterpolator(HOME, t0=0.0)
    s = MotionState.at_rest(HOME)
    far = HOME + 0.8
    qs, vs, accs = [], [], []
    for k in range(4000):
        t = k * DT
        if k % 2 == 0:
            interp.push(far if k < 2000 else far - 0.3 * (k - 2000) * DT, t)  # hold, then move at 0.3 rad/s
        s = limit_rate(limits, interp.sample(t), s, DT, interp.velocity(t))
        qs.append(s.q), vs.append(s.dq), accs.append(s.ddq)
    qs, vs, accs = np.array(qs), np.array(vs), np.array(accs)
    jerks = np.diff(np.vstack([np.zeros(7), accs]), axis=0) / DT
    _assert_within(limits, vs, accs, jerks)
    assert (qs[:2000] - HOME).max() <= 0.8 + 1e-3  # arrives without overshoot
    np.testing.assert_allclose(qs[1999], far, atol=1e-6)
    np.testing.assert_allclose(vs[-1], -0.3, atol=1e-3)  # then rides along with the moving stream
