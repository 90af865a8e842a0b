"""Property-based checks (hypothesis): invariants that hold for every input, sigma and schedule."""

import pytest

hypothesis = pytest.importorskip("hypothesis")
torch = pytest.importorskip("torch")

import tempfile  # noqa: E402

from hypothesis import given, settings  # noqa: E402
from hypothesis.configuration import set_hypothesis_home_dir  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from factr_curriculum.config import (  # noqa: E402
    BlurOperatorConfig,
    CosineSchedulerConfig,
    DownsampleOperatorConfig,
    ExponentialSchedulerConfig,
    LinearSchedulerConfig,
    StepSchedulerConfig,
)
from factr_curriculum.operators import BlurOperator, DownsampleOperator  # noqa: E402
from factr_curriculum.schedulers import (  # noqa: E402
    CosineScheduler,
    ExponentialScheduler,
    LinearScheduler,
    StepScheduler,
)

# keep hypothesis' example database and caches out of the working tree
set_hypothesis_home_dir(tempfile.mkdtemp(prefix="factr-curriculum-hypothesis-"))
FAST = settings(max_examples=60, deadline=None, database=None)
images = st.tuples(st.integers(1, 2), st.integers(1, 3), st.integers(1, 13), st.integers(1, 13), st.integers(0, 10**6))
sigmas = st.floats(0.05, 40.0, allow_nan=False)


def _rand(shape):
    return torch.rand(shape[:4], generator=torch.Generator().manual_seed(shape[4]), dtype=torch.float64) * 10 - 5


@FAST
@given(images, sigmas, st.sampled_from(["reflect", "replicate"]))
def test_blur_output_is_a_convex_combination_of_its_line(shape, sigma, padding):
    """Reflect/replicate borders and normalised non-negative taps: every output lies within the input's range
    (zero padding would break this for images of positive values)."""
    x = _rand(shape)
    y = BlurOperator(BlurOperatorConfig(space="pixel", padding=padding))(x, sigma, training=True)
    lo = x.amin(dim=(-2, -1), keepdim=True) - 1e-9
    hi = x.amax(dim=(-2, -1), keepdim=True) + 1e-9
    assert ((y >= lo) & (y <= hi)).all()


@FAST
@given(images, sigmas)
def test_pixel_blur_is_separable_in_either_order(shape, sigma):
    x = _rand(shape)
    tok = BlurOperator(BlurOperatorConfig(space="latent", axis="tokens"))
    feat = BlurOperator(BlurOperatorConfig(space="latent", axis="features"))
    pixel = BlurOperator(BlurOperatorConfig(space="pixel"))(x, sigma, training=True)
    h_then_w = feat(tok(x, sigma, True), sigma, True)
    w_then_h = tok(feat(x, sigma, True), sigma, True)
    torch.testing.assert_close(pixel, h_then_w)
    torch.testing.assert_close(pixel, w_then_h)


@FAST
@given(images, st.floats(0.0, 30.0, allow_nan=False))
def test_downsample_only_raises_values_and_outputs_existing_ones(shape, sigma):
    x = _rand(shape)
    y = DownsampleOperator(DownsampleOperatorConfig(space="pixel"))(x, sigma, training=True)
    assert y.shape == x.shape and (y >= x).all()
    for b in range(x.shape[0]):
        for c in range(x.shape[1]):
            assert set(y[b, c].flatten().tolist()) <= set(x[b, c].flatten().tolist())


@FAST
@given(images, st.floats(1.5, 30.0))
def test_downsample_is_idempotent(shape, sigma):
    op = DownsampleOperator(DownsampleOperatorConfig(space="pixel"))
    x = _rand(shape)
    once = op(x, sigma, training=True)
    assert torch.equal(op(once, sigma, training=True), once)


schedules = st.sampled_from([
    (LinearScheduler, LinearSchedulerConfig, {}),
    (CosineScheduler, CosineSchedulerConfig, {}),
    (ExponentialScheduler, ExponentialSchedulerConfig, {"rate": 3.0}),
    (StepScheduler, StepSchedulerConfig, {"d_steps": 3}),
])


@FAST
@given(schedules, st.floats(0.0, 50.0), st.floats(0.0, 1.0), st.integers(1, 5000), st.floats(0.0, 0.99))
def test_schedules_stay_between_final_and_initial_and_never_rise(sched, sigma0, final_frac, total, warm_frac):
    cls, cfg_cls, extra = sched
    warmup = int(warm_frac * total) if total > 1 else 0
    warmup = min(warmup, total - 1)
    cfg = cfg_cls(sigma0=sigma0, sigma_final=sigma0 * final_frac, warmup_steps=warmup, **extra)
    s = cls(cfg, total_steps=total)
    steps = sorted({0, warmup, warmup + 1, total // 3, total - 1, total, total + 7})
    values = [s.sigma(n) for n in steps]
    assert all(cfg.sigma_final <= v <= cfg.sigma0 for v in values)
    assert all(b <= a for a, b in zip(values, values[1:]))
    assert s.sigma(warmup) == cfg.sigma0 and s.sigma(total) == cfg.sigma_final


metric_runs = st.lists(
    st.tuples(st.integers(1, 60), st.floats(0.0, 1.0), st.floats(0.01, 5.0)), min_size=1, max_size=40
)


@FAST
@given(metric_runs, st.sampled_from(["force_attention", "val_loss"]), st.booleans(), st.integers(0, 40))
def test_adaptive_never_rises_stays_in_range_and_resumes_exactly(run, signal, guarantee_end, split):
    """Any metric sequence: sigma only goes down, within [sigma_final, sigma0], ends at sigma_final when the end
    is guaranteed, and a state saved at any point continues identically."""
    import json

    from factr_curriculum.adaptive import AdaptiveScheduler
    from factr_curriculum.config import AdaptiveSchedulerConfig

    extra = {"patience": 2} if signal == "val_loss" else {"target_attention": 0.4, "fast_decay_steps": 300}
    cfg = AdaptiveSchedulerConfig(signal=signal, sigma0=3.0, sigma_final=0.5, warmup_steps=50,
                                  guarantee_end=guarantee_end, **extra)
    total = 1500
    a, b = AdaptiveScheduler(cfg, total_steps=total), None
    step, previous = 0, a.sigma(0)
    for i, (gap, share, loss) in enumerate(run):
        if i == split:
            b = AdaptiveScheduler(cfg, total_steps=total)
            b.load_state_dict(json.loads(json.dumps(a.state_dict())))
        step += gap
        metrics = {"force_attention": share, "val_loss": loss}
        a.observe(step, metrics)
        if b is not None:
            b.observe(step, metrics)
            assert b.sigma(step) == a.sigma(step)
        now = a.sigma(step)
        assert 0.5 <= now <= 3.0 and now <= previous
        previous = now
    if guarantee_end:
        assert a.sigma(total) == 0.5
