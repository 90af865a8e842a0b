"""The adaptive scheduler on synthetic metric sequences: force-attention rule and validation-loss plateaus."""

import json

import pydantic
import pytest

from factr_api.testing.conformance import CurriculumSchedulerConformance
from factr_curriculum.adaptive import AdaptiveScheduler
from factr_curriculum.config import AdaptiveSchedulerConfig

N = 1000


def attention(total=N, **kw):
    kw.setdefault("smoothing", 0.0)
    kw.setdefault("guarantee_end", False)
    return AdaptiveScheduler(AdaptiveSchedulerConfig(signal="force_attention", **kw), total_steps=total)


def plateau(total=N, **kw):
    kw.setdefault("guarantee_end", False)
    return AdaptiveScheduler(AdaptiveSchedulerConfig(signal="val_loss", **kw), total_steps=total)


def feed(sched, steps, key, values):
    for s, v in zip(steps, values):
        sched.observe(s, {key: v})


# -- force attention ------------------------------------------------------------------------------------------


def test_holds_while_the_policy_ignores_force():
    s = attention(sigma0=4.0, target_attention=0.3)
    feed(s, range(0, N, 10), "force_attention", [0.1] * 100)
    assert all(s.sigma(n) == 4.0 for n in range(0, N + 1, 50))
    assert s.decays == 0


def test_decays_at_the_fast_rate_once_force_is_attended_never_during_warmup():
    s = attention(sigma0=4.0, warmup_steps=100, target_attention=0.3, fast_decay_steps=200)
    feed(s, range(0, 101, 10), "force_attention", [0.9] * 11)  # all inside the warm-up
    assert s.sigma(100) == 4.0 and s.decays == 0
    s.observe(110, {"force_attention": 0.9})
    assert s.sigma(110) == pytest.approx(4.0 - 4.0 * 10 / 200)
    feed(s, range(120, 301, 10), "force_attention", [0.9] * 19)
    assert s.sigma(300) == pytest.approx(0.0, abs=1e-12)
    s.observe(400, {"force_attention": 0.9})
    assert s.sigma(400) == 0.0  # never below sigma_final


def test_decay_does_not_depend_on_how_often_the_trainer_observes():
    often = attention(sigma0=4.0, fast_decay_steps=400)
    rarely = attention(sigma0=4.0, fast_decay_steps=400)
    feed(often, range(10, 301, 10), "force_attention", [0.5] * 30)
    feed(rarely, range(50, 301, 50), "force_attention", [0.5] * 6)
    assert often.sigma(300) == pytest.approx(rarely.sigma(300)) == pytest.approx(4.0 * (1 - 300 / 400))


def test_release_pauses_when_force_attention_drops():
    s = attention(sigma0=2.0, target_attention=0.4, fast_decay_steps=100)
    feed(s, [10, 20, 30], "force_attention", [0.5, 0.5, 0.5])  # 30 steps of release
    level = s.sigma(30)
    assert level == pytest.approx(2.0 * (1 - 30 / 100))
    feed(s, [40, 50, 60, 70], "force_attention", [0.2, 0.1, 0.39, 0.0])  # below target: hold
    assert s.sigma(70) == level
    s.observe(80, {"force_attention": 0.4})  # at target counts as attended: only the last 10 steps decay
    assert s.sigma(80) == pytest.approx(level - 2.0 * 10 / 100)


def test_smoothing_delays_the_decision_by_the_ema():
    s = attention(sigma0=1.0, target_attention=0.6, smoothing=0.5, fast_decay_steps=100)
    # EMA: 0, 0, 0.5, 0.75 -> only the fourth observation reaches the target
    feed(s, [10, 20, 30], "force_attention", [0.0, 0.0, 1.0])
    assert s.sigma(30) == 1.0 and s.ema == pytest.approx(0.5)
    s.observe(40, {"force_attention": 1.0})
    assert s.ema == pytest.approx(0.75) and s.sigma(40) == pytest.approx(0.9)


def test_guarantee_end_caps_by_the_linear_schedule():
    s = attention(sigma0=4.0, warmup_steps=200, guarantee_end=True, sigma_final=0.5)
    feed(s, range(0, N, 20), "force_attention", [0.0] * 50)  # never attends: linear
    for n in (0, 200, 600, 999, 1000, 1200):
        linear = 4.0 if n <= 200 else max(0.5, 0.5 + 3.5 * (1 - (n - 200) / 800))
        assert s.sigma(n) == pytest.approx(linear)


def test_attending_policy_finishes_before_the_linear_deadline():
    s = attention(sigma0=4.0, guarantee_end=True, target_attention=0.3)  # fast: half the span
    feed(s, range(10, 501, 10), "force_attention", [0.8] * 50)
    assert s.sigma(480) < 0.5 * 4.0 * (1 - 480 / N)  # well below the linear deadline
    assert s.sigma(500) == pytest.approx(0.0, abs=1e-9)


def test_missing_nan_and_out_of_range_values():
    s = attention(sigma0=1.0)
    s.observe(10, {"loss": 0.3})
    s.observe(20, {"force_attention": float("nan")})
    assert s.ema is None and s.last_step is None
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        s.observe(30, {"force_attention": 1.5})


# -- validation-loss plateau --------------------------------------------------------------------------------


def test_plateau_of_patience_observations_removes_one_decay_step():
    s = plateau(sigma0=4.0, patience=3, decay_step=0.25)
    losses = [1.0, 0.9, 0.8, 0.8, 0.81, 0.8, 0.85, 0.7, 0.7, 0.7, 0.7]
    levels = []
    for i, v in enumerate(losses):
        s.observe(10 * (i + 1), {"val_loss": v})
        levels.append(s.sigma(10 * (i + 1)))
    # three observations without improvement after 0.8 -> decay at the 6th; 0.7 improves; three more -> decay
    assert levels == [4.0, 4.0, 4.0, 4.0, 4.0, 3.0, 3.0, 3.0, 3.0, 3.0, 2.0]
    assert s.best == 0.7 and s.bad == 0 and s.decays == 2


def test_min_delta_makes_small_gains_count_as_a_plateau():
    s = plateau(sigma0=2.0, patience=2, min_delta=0.05, decay_step=0.5)
    feed(s, [1, 2, 3], "val_loss", [1.0, 0.97, 0.96])  # gains of 0.03 and 0.01 are below min_delta
    assert s.sigma(3) == 1.0


def test_plateau_during_warmup_does_not_count():
    s = plateau(sigma0=2.0, warmup_steps=100, patience=2, decay_step=0.5)
    feed(s, [20, 40, 60, 80, 100], "val_loss", [1.0] * 5)
    assert s.sigma(100) == 2.0 and s.bad == 0
    feed(s, [120, 140], "val_loss", [1.0, 1.0])
    assert s.sigma(140) == 1.0


def test_plateau_floor_is_sigma_final():
    s = plateau(sigma0=2.0, sigma_final=0.5, patience=1, decay_step=0.75)
    feed(s, [1, 2, 3, 4], "val_loss", [1.0, 1.0, 1.0, 1.0])
    assert s.sigma(4) == 0.5


# -- state ----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("make", [
    lambda: attention(sigma0=4.0, smoothing=0.3, target_attention=0.3),
    lambda: plateau(sigma0=4.0, patience=2),
])
def test_the_conformance_sequence_really_moves_the_state(make):
    """The shipped round-trip check is only meaningful if its synthetic metrics change the state."""
    s = make()
    start = s.state_dict()
    for step, m in _conformance_metrics(N):
        s.observe(step, m)
    assert s.state_dict() != start and s.decays > 0


def _conformance_metrics(total):
    suite = CurriculumSchedulerConformance()
    suite.total_steps = total
    return list(suite.metrics_sequence())


def test_state_is_json_and_round_trips_mid_plateau():
    a = plateau(sigma0=3.0, patience=3)
    feed(a, [1, 2, 3, 4], "val_loss", [1.0, 0.9, 0.95, 0.95])  # two bad observations pending
    b = plateau(sigma0=3.0, patience=3)
    b.load_state_dict(json.loads(json.dumps(a.state_dict())))
    assert b.bad == 2 and b.best == 0.9
    a.observe(5, {"val_loss": 0.95})
    b.observe(5, {"val_loss": 0.95})
    assert a.sigma(5) == b.sigma(5) == pytest.approx(3.0 * 0.75)


def test_loading_a_state_of_another_signal_is_refused():
    with pytest.raises(ValueError, match="signal"):
        plateau().load_state_dict(attention().state_dict())
    with pytest.raises(ValueError, match="lacks"):
        plateau().load_state_dict({"signal": "val_loss"})


def test_fields_of_the_other_signal_are_rejected():
    with pytest.raises(pydantic.ValidationError, match="patience only applies to signal: val_loss"):
        AdaptiveSchedulerConfig(signal="force_attention", patience=4)
    with pytest.raises(pydantic.ValidationError, match="target_attention only applies"):
        AdaptiveSchedulerConfig(signal="val_loss", target_attention=0.5)
