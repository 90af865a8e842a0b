"""Every operator (each space and axis) and every scheduler keeps factr's curriculum contract."""

import pytest

from factr_api.testing.conformance import (
    CurriculumOperatorConformance,
    CurriculumSchedulerConformance,
    RegistrationConformance,
)
from factr_curriculum import plugin
from factr_curriculum.config import (
    AdaptiveSchedulerConfig,
    BlurOperatorConfig,
    ConstantSchedulerConfig,
    CosineSchedulerConfig,
    DownsampleOperatorConfig,
    ExponentialSchedulerConfig,
    LinearSchedulerConfig,
    StepSchedulerConfig,
)

pytest.importorskip("torch")

from factr_curriculum.adaptive import AdaptiveScheduler  # noqa: E402
from factr_curriculum.operators import BlurOperator, DownsampleOperator  # noqa: E402
from factr_curriculum.schedulers import (  # noqa: E402
    ConstantScheduler,
    CosineScheduler,
    ExponentialScheduler,
    LinearScheduler,
    StepScheduler,
)


class TestRegistration(RegistrationConformance):
    plugin_module = plugin
    expected = {
        ("curriculum_operator", "blur"),
        ("curriculum_operator", "downsample"),
        *{("curriculum_scheduler", t) for t in ("constant", "linear", "cosine", "exponential", "step", "adaptive")},
    }


class TestPixelBlur(CurriculumOperatorConformance):
    def make(self):
        return BlurOperator(BlurOperatorConfig(space="pixel"))


class TestPixelBlurReplicate(CurriculumOperatorConformance):
    def make(self):
        return BlurOperator(BlurOperatorConfig(space="pixel", padding="replicate"))


class TestLatentBlurTokens(CurriculumOperatorConformance):
    def make(self):
        return BlurOperator(BlurOperatorConfig(space="latent", axis="tokens"))


class TestLatentBlurFeatures(CurriculumOperatorConformance):
    def make(self):
        return BlurOperator(BlurOperatorConfig(space="latent", axis="features"))


class TestPixelDownsample(CurriculumOperatorConformance):
    def make(self):
        return DownsampleOperator(DownsampleOperatorConfig(space="pixel"))


class TestLatentDownsampleTokens(CurriculumOperatorConformance):
    def make(self):
        return DownsampleOperator(DownsampleOperatorConfig(space="latent", axis="tokens"))


class TestLatentDownsampleFeatures(CurriculumOperatorConformance):
    def make(self):
        return DownsampleOperator(DownsampleOperatorConfig(space="latent", axis="features"))


class TestConstant(CurriculumSchedulerConformance):
    def make(self):
        return ConstantScheduler(ConstantSchedulerConfig(sigma0=2.0))


class TestLinear(CurriculumSchedulerConformance):
    def make(self):
        return LinearScheduler(LinearSchedulerConfig(sigma0=4.0, warmup_steps=20), total_steps=self.total_steps)


class TestCosine(CurriculumSchedulerConformance):
    def make(self):
        return CosineScheduler(CosineSchedulerConfig(sigma0=4.0, sigma_final=0.5), total_steps=self.total_steps)


class TestExponential(CurriculumSchedulerConformance):
    def make(self):
        cfg = ExponentialSchedulerConfig(sigma0=4.0, warmup_steps=10)
        return ExponentialScheduler(cfg, total_steps=self.total_steps)


class TestStep(CurriculumSchedulerConformance):
    def make(self):
        return StepScheduler(StepSchedulerConfig(sigma0=4.0, d_steps=5), total_steps=self.total_steps)


class TestAdaptiveAttention(CurriculumSchedulerConformance):
    def make(self):
        cfg = AdaptiveSchedulerConfig(sigma0=4.0, warmup_steps=20, target_attention=0.3)
        return AdaptiveScheduler(cfg, total_steps=self.total_steps)


class TestAdaptiveAttentionUncapped(CurriculumSchedulerConformance):
    def make(self):
        cfg = AdaptiveSchedulerConfig(sigma0=4.0, guarantee_end=False, target_attention=0.3)
        return AdaptiveScheduler(cfg, total_steps=self.total_steps)


class TestAdaptivePlateau(CurriculumSchedulerConformance):
    def make(self):
        cfg = AdaptiveSchedulerConfig(sigma0=4.0, signal="val_loss", patience=2, guarantee_end=False)
        return AdaptiveScheduler(cfg, total_steps=self.total_steps)
