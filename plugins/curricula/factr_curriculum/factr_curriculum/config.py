"""Config classes of the curriculum operators and schedulers (pydantic only: loaded by `factr plugins`).

YAML (under ``train.curriculum``)::

    operator:  {type: blur, space: latent, axis: features}
    scheduler: {type: linear, sigma0: 5.0, warmup_steps: 1000, sigma_final: 0.0}

sigma is in the operator's units: a Gaussian standard deviation in pixels / tokens / features for `blur`, a
max-pooling kernel size for `downsample` (see `factr_curriculum.scale`).
"""

from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field, model_validator

from factr_api.config.base import PluginConfig

Space = Literal["pixel", "latent"]
Axis = Literal["tokens", "features"]


class _OperatorConfig(PluginConfig):
    space: Space = Field(
        "latent",
        description="pixel: images (B, C, H, W) before normalisation; latent: vision tokens (B, N, D). "
        "The paper's FACTR runs use latent blur.",
    )
    axis: Optional[Axis] = Field(
        None,
        description="latent only: the axis of (B, N, D) to act along; default features (works with a "
        "class-token-only encoder, N = 1)",
    )

    @model_validator(mode="after")
    def _axis_only_for_latent(self):
        if self.space == "pixel" and self.axis is not None:
            raise ValueError("axis applies only to space: latent (pixel operators act on both H and W); remove it")
        return self

    @property
    def latent_axis(self) -> Axis:
        return self.axis or "features"


class BlurOperatorConfig(_OperatorConfig):
    """Gaussian blur with standard deviation sigma (separable in pixel space, 1-D along `axis` in latent space)."""

    type: Literal["blur"] = "blur"
    padding: Literal["reflect", "replicate"] = Field(
        "reflect",
        description="how the signal continues past its ends (never zeros, which would darken borders): "
        "reflect mirrors without repeating the edge sample (d c b | a b c d), replicate repeats it",
    )
    truncate: float = Field(3.0, gt=0, le=10, description="kernel radius = ceil(truncate * sigma)")


class DownsampleOperatorConfig(_OperatorConfig):
    """Max pooling with kernel = stride = round(sigma), then nearest interpolation back to the input size."""

    type: Literal["downsample"] = "downsample"


# -- schedulers ------------------------------------------------------------------------------------------------


class _SigmaConfig(PluginConfig):
    sigma0: float = Field(5.0, ge=0, description="initial scale, held through the warm-up")


class _DecayConfig(_SigmaConfig):
    total_steps: Optional[int] = Field(
        None, ge=1, description="step at which sigma reaches sigma_final; default: the train job's steps"
    )
    warmup_steps: int = Field(0, ge=0, description="steps at the start that hold sigma0 (the decay starts after)")
    sigma_final: float = Field(0.0, ge=0, description="sigma never goes below it and reaches it at total_steps")

    @model_validator(mode="after")
    def _check_range(self):
        if self.sigma_final > self.sigma0:
            raise ValueError(
                f"sigma_final ({self.sigma_final}) must not exceed sigma0 ({self.sigma0}): the curriculum decays"
            )
        if self.total_steps is not None and self.warmup_steps >= self.total_steps:
            raise ValueError(
                f"warmup_steps ({self.warmup_steps}) must be smaller than total_steps ({self.total_steps})"
            )
        return self


class ConstantSchedulerConfig(_SigmaConfig):
    """sigma_n = sigma0 for every step (the paper's fixed-scale ablation)."""

    type: Literal["constant"] = "constant"


class LinearSchedulerConfig(_DecayConfig):
    type: Literal["linear"] = "linear"


class CosineSchedulerConfig(_DecayConfig):
    type: Literal["cosine"] = "cosine"


class ExponentialSchedulerConfig(_DecayConfig):
    type: Literal["exponential"] = "exponential"
    rate: float = Field(
        5.0, gt=0, le=50, description="sigma falls like exp(-rate * progress): e^-5 of the way left at the end"
    )


class StepSchedulerConfig(_DecayConfig):
    type: Literal["step"] = "step"
    d_steps: int = Field(4, ge=2, description="number of equal drops over the decay span")


_ATTENTION_ONLY = ("target_attention", "smoothing", "fast_decay_steps")
_LOSS_ONLY = ("patience", "min_delta", "decay_step")


class AdaptiveSchedulerConfig(_DecayConfig):
    """Decays sigma from a measured signal; see `factr_curriculum.adaptive` for the exact rule."""

    type: Literal["adaptive"] = "adaptive"
    signal: Literal["force_attention", "val_loss"] = Field(
        "force_attention",
        description="force_attention: metric 'force_attention' (force share of decoder cross-attention, 0..1); "
        "val_loss: metric 'val_loss' (plateau detection)",
    )
    guarantee_end: bool = Field(
        True,
        description="sigma never exceeds the linear schedule from sigma0 to sigma_final, so a run always ends "
        "with clean inputs even if the signal never triggers a decay",
    )
    # force_attention signal
    target_attention: float = Field(0.3, gt=0, lt=1, description="force share at or above which sigma decays")
    smoothing: float = Field(0.5, ge=0, lt=1, description="EMA factor on force_attention (0: no smoothing)")
    fast_decay_steps: Optional[int] = Field(
        None, ge=1,
        description="steps a full decay takes while the force share is at target; default: half the decay span",
    )
    # val_loss signal
    patience: int = Field(3, ge=1, description="observations without improvement that trigger one decay step")
    min_delta: float = Field(0.0, ge=0, description="an improvement must lower the best val_loss by more than this")
    decay_step: float = Field(0.25, gt=0, le=1, description="fraction of (sigma0 - sigma_final) one plateau removes")

    @model_validator(mode="after")
    def _fields_match_signal(self):
        unused = _LOSS_ONLY if self.signal == "force_attention" else _ATTENTION_ONLY
        stray = sorted(set(unused) & self.model_fields_set)
        if stray:
            other = "val_loss" if self.signal == "force_attention" else "force_attention"
            verb = "applies" if len(stray) == 1 else "apply"
            raise ValueError(
                f"{', '.join(stray)} only {verb} to signal: {other} (this scheduler uses {self.signal}); remove it"
            )
        return self
