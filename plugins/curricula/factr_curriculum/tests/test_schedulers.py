"""Scheduler values: the paper's formulas, warm-up, final sigma, boundaries, bad configs."""

import math

import pydantic
import pytest

from factr_api.errors import ConfigError
from factr_api.interfaces import BuildContext
from factr_curriculum.config import (
    ConstantSchedulerConfig,
    CosineSchedulerConfig,
    ExponentialSchedulerConfig,
    LinearSchedulerConfig,
    StepSchedulerConfig,
)
from factr_curriculum.schedulers import (
    ConstantScheduler,
    CosineScheduler,
    ExponentialScheduler,
    LinearScheduler,
    StepScheduler,
)

N = 1000


def test_paper_formulas_without_warmup_or_final_sigma():
    s0 = 6.0
    lin = LinearScheduler(LinearSchedulerConfig(sigma0=s0), total_steps=N)
    cos = CosineScheduler(CosineSchedulerConfig(sigma0=s0), total_steps=N)
    stp = StepScheduler(StepSchedulerConfig(sigma0=s0, d_steps=4), total_steps=N)
    for n in range(0, N + 1):
        assert lin.sigma(n) == pytest.approx(s0 * (1 - n / N), abs=1e-12)
        assert cos.sigma(n) == pytest.approx(s0 / 2 * (1 + math.cos(n * math.pi / N)), abs=1e-12)
        assert stp.sigma(n) == pytest.approx(s0 * (1 - math.floor(n / (N / 4)) / 4), abs=1e-12)


def test_step_levels_change_exactly_at_multiples_of_n_over_d():
    stp = StepScheduler(StepSchedulerConfig(sigma0=4.0, d_steps=4), total_steps=N)
    assert [stp.sigma(n) for n in (0, 249, 250, 499, 500, 749, 750, 999, 1000)] == [
        4.0, 4.0, 3.0, 3.0, 2.0, 2.0, 1.0, 1.0, 0.0
    ]


def test_exponential_decays_like_exp_minus_rate_and_ends_at_final():
    rate = 5.0
    exp = ExponentialScheduler(ExponentialSchedulerConfig(sigma0=8.0, rate=rate), total_steps=N)
    floor = math.exp(-rate)
    for n in (0, 1, 100, 500, 999, 1000):
        expected = 8.0 * (math.exp(-rate * n / N) - floor) / (1 - floor)
        assert exp.sigma(n) == pytest.approx(expected, abs=1e-12)
    # each step multiplies (sigma + shift) by the same alpha = exp(-rate / N) < 1: the paper's sigma0 * alpha^n
    shift = 8.0 * floor / (1 - floor)
    ratios = [(exp.sigma(n + 1) + shift) / (exp.sigma(n) + shift) for n in (0, 300, 900)]
    for r in ratios:
        assert r == pytest.approx(math.exp(-rate / N), rel=1e-12)
    assert exp.sigma(N) == 0.0


@pytest.mark.parametrize("cls, cfg", [
    (LinearScheduler, LinearSchedulerConfig), (CosineScheduler, CosineSchedulerConfig),
    (ExponentialScheduler, ExponentialSchedulerConfig), (StepScheduler, StepSchedulerConfig),
])
def test_warmup_holds_sigma0_then_decays_to_final_at_total_steps(cls, cfg):
    sched = cls(cfg(sigma0=5.0, warmup_steps=200, sigma_final=1.0), total_steps=N)
    assert all(sched.sigma(n) == 5.0 for n in range(0, 201))
    assert sched.sigma(N) == 1.0 and sched.sigma(N + 5000) == 1.0
    values = [sched.sigma(n) for n in range(0, N + 1)]
    assert min(values) == 1.0 and max(values) == 5.0
    assert all(b <= a for a, b in zip(values, values[1:]))
    if cls is not StepScheduler:
        assert sched.sigma(201) < 5.0  # the decay starts right after the warm-up


def test_warmup_adjusts_the_decay_formula():
    """After warm-up w the decay runs over N - w steps: its midpoint is at w + (N - w) / 2."""
    lin = LinearScheduler(LinearSchedulerConfig(sigma0=4.0, warmup_steps=200, sigma_final=1.0), total_steps=N)
    cos = CosineScheduler(CosineSchedulerConfig(sigma0=4.0, warmup_steps=200, sigma_final=1.0), total_steps=N)
    assert lin.sigma(600) == pytest.approx(2.5) and cos.sigma(600) == pytest.approx(2.5)
    assert lin.sigma(400) == pytest.approx(1.0 + 3.0 * 0.75)
    assert cos.sigma(400) == pytest.approx(1.0 + 3.0 * (1 + math.cos(math.pi / 4)) / 2)
    stp = StepScheduler(StepSchedulerConfig(sigma0=4.0, warmup_steps=200, d_steps=2), total_steps=N)
    assert [stp.sigma(n) for n in (599, 600, 999, 1000)] == [4.0, 2.0, 2.0, 0.0]


def test_constant_is_sigma0_forever():
    c = ConstantScheduler(ConstantSchedulerConfig(sigma0=3.0))
    assert {c.sigma(n) for n in (0, 1, 10**6)} == {3.0}
    assert c.state_dict() == {}


def test_total_steps_from_config_or_from_the_trainer():
    own = LinearScheduler.from_config(LinearSchedulerConfig(total_steps=500), BuildContext(extras={"total_steps": 9}))
    assert own.total_steps == 500  # the config's span wins (decay faster than the run, then hold)
    given = LinearScheduler.from_config(LinearSchedulerConfig(), BuildContext(extras={"total_steps": 800}))
    assert given.total_steps == 800 and given.sigma(400) == pytest.approx(2.5)


def test_missing_total_steps_is_a_clear_config_error():
    with pytest.raises(ConfigError) as err:
        LinearScheduler.from_config(LinearSchedulerConfig(), BuildContext())
    assert err.value.path == "train.curriculum.scheduler.total_steps"
    assert "total_steps" in str(err.value)


def test_warmup_longer_than_the_run_is_a_config_error():
    with pytest.raises(ConfigError) as err:
        LinearScheduler(LinearSchedulerConfig(warmup_steps=1000), total_steps=1000)
    assert err.value.path == "train.curriculum.scheduler.warmup_steps"


@pytest.mark.parametrize("bad, words", [
    (dict(sigma0=1.0, sigma_final=2.0), "must not exceed sigma0"),
    (dict(warmup_steps=10, total_steps=10), "smaller than total_steps"),
    (dict(sigma0=-1.0), "greater than or equal"),
    (dict(sigmo=1.0), "Extra inputs"),
])
def test_bad_configs_are_rejected_with_a_reason(bad, words):
    with pytest.raises(pydantic.ValidationError, match=words):
        LinearSchedulerConfig(**bad)


def test_step_needs_at_least_two_drops():
    with pytest.raises(pydantic.ValidationError):
        StepSchedulerConfig(d_steps=1)


def test_state_dict_keeps_the_decay_span():
    a = CosineScheduler(CosineSchedulerConfig(sigma0=2.0), total_steps=300)
    b = CosineScheduler(CosineSchedulerConfig(sigma0=2.0), total_steps=999)
    b.load_state_dict(a.state_dict())
    assert [b.sigma(n) for n in range(0, 320)] == [a.sigma(n) for n in range(0, 320)]


def test_step_must_be_a_non_negative_integer():
    lin = LinearScheduler(LinearSchedulerConfig(), total_steps=10)
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError):
            lin.sigma(bad)
