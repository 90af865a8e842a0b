"""The curriculum operators beta_P (pixel space) and beta_L (latent space) of the paper.

Call them as ``op(x, sigma, training=module.training)``: the base class returns `x` itself (the same object)
when not training or when sigma <= 0, so an evaluated or deployed policy can never see a degraded input (the
reference implementation blurred at deployment; this makes that impossible).

Where the trainer applies them:
- space ``pixel``: on the image batch (..., C, H, W) *before* normalisation (mean/std or ImageNet statistics) and
  after augmentation, so the blur mixes real intensities and the border continuation (reflect/replicate) is in
  pixel units. Floating images (0..1 or 0..255) stay floating; uint8 images come back as uint8.
- space ``latent``: on the vision tokens z^V (..., N, D) the encoder returns, before they enter the transformer,
  along ``axis`` tokens (N) or features (D).

Both operators are differentiable (blur is linear; max pooling routes the gradient to each block's maximum), run
on whatever device `x` is on, and act on each sample of the batch independently.
"""

from __future__ import annotations

import torch

from factr_api.interfaces import CurriculumOperator
from factr_curriculum.config import BlurOperatorConfig, DownsampleOperatorConfig
from factr_curriculum.kernels import blur_axes, maxpool_nearest_1d, maxpool_nearest_2d
from factr_curriculum.scale import downsample_factor

_AXIS = {"tokens": -2, "features": -1}


class _SpaceOperator(CurriculumOperator):
    def __init__(self, config):
        self.config = config
        # `space` is a class attribute on the interface; each instance carries its configured one.
        self.space = config.space
        self.axis = config.latent_axis if config.space == "latent" else None

    def _check(self, x) -> None:
        if not isinstance(x, torch.Tensor):
            raise TypeError(f"{type(self).__name__} expects a torch.Tensor, got {type(x).__name__}")
        if x.ndim < 2:
            want = "(..., H, W) images" if self.space == "pixel" else "(..., N, D) tokens"
            raise ValueError(f"{type(self).__name__} ({self.space}) expects {want}, got shape {tuple(x.shape)}")

    def __repr__(self) -> str:
        where = self.space if self.axis is None else f"{self.space}, axis={self.axis}"
        return f"{type(self).__name__}({where})"


class BlurOperator(_SpaceOperator):
    """Gaussian blur, sigma = standard deviation in samples (pixels, tokens or features)."""

    type_name = "blur"
    Config = BlurOperatorConfig

    def _apply(self, x, sigma: float):
        self._check(x)
        axes = (-2, -1) if self.space == "pixel" else (_AXIS[self.axis],)
        return blur_axes(x, sigma, axes, truncate=self.config.truncate, padding=self.config.padding)


class DownsampleOperator(_SpaceOperator):
    """MaxPool (kernel = stride = round-half-up(sigma)) then nearest interpolation back to the input size."""

    type_name = "downsample"
    Config = DownsampleOperatorConfig

    def _apply(self, x, sigma: float):
        self._check(x)
        k = downsample_factor(sigma)
        if self.space == "pixel":
            return maxpool_nearest_2d(x, k)
        return maxpool_nearest_1d(x, k, _AXIS[self.axis])
