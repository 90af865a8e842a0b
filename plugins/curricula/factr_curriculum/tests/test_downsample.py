"""Downsample (MaxPool then nearest back): the sigma -> kernel rule, shapes and values by hand."""

import numpy as np
import pytest

from factr_curriculum.scale import downsample_factor

torch = pytest.importorskip("torch")

from factr_curriculum.config import DownsampleOperatorConfig  # noqa: E402
from factr_curriculum.operators import DownsampleOperator  # noqa: E402


def down(space="pixel", **kw):
    return DownsampleOperator(DownsampleOperatorConfig(space=space, **kw))


@pytest.mark.parametrize(
    "sigma, k", [(0.2, 1), (1.0, 1), (1.49, 1), (1.5, 2), (2.0, 2), (2.5, 3), (3.2, 3), (7.5, 8), (16.0, 16)]
)
def test_sigma_is_the_pooling_kernel_rounded_half_up(sigma, k):
    assert downsample_factor(sigma) == k


def test_factor_never_rises_as_sigma_falls():
    sigmas = np.linspace(20, 0, 2001)
    ks = [downsample_factor(float(s)) for s in sigmas]
    assert all(b <= a for a, b in zip(ks, ks[1:]))


def test_pixel_blocks_by_hand():
    x = torch.arange(16.0).view(1, 1, 4, 4)
    y = down("pixel")(x, 2.0, training=True)
    expected = torch.tensor([[5, 5, 7, 7], [5, 5, 7, 7], [13, 13, 15, 15], [13, 13, 15, 15]], dtype=torch.float32)
    assert torch.equal(y[0, 0], expected)


def test_partial_last_block_when_size_is_not_a_multiple():
    x = torch.arange(25.0).view(1, 1, 5, 5)  # k = 2: blocks rows {0,1},{2,3},{4}
    y = down("pixel")(x, 2.0, training=True)[0, 0]
    assert y.shape == (5, 5)
    assert y[0].tolist() == [6, 6, 8, 8, 9]
    assert y[4].tolist() == [21, 21, 23, 23, 24]


def test_nearest_interpolation_equals_torch_interpolate_when_divisible():
    F = torch.nn.functional
    x = torch.rand(3, 3, 24, 36)
    k = 3
    ref = F.interpolate(F.max_pool2d(x, k), size=(24, 36), mode="nearest")
    assert torch.equal(down("pixel")(x, 3.0, training=True), ref)


def test_kernel_larger_than_the_image_takes_the_global_max_per_channel():
    x = torch.rand(2, 3, 6, 5)
    y = down("pixel")(x, 50.0, training=True)
    assert torch.equal(y, x.amax(dim=(-2, -1), keepdim=True).expand_as(x))


def test_sigma_below_one_and_a_half_is_identity():
    x = torch.rand(1, 3, 8, 8)
    assert torch.equal(down("pixel")(x, 1.2, training=True), x)


def test_latent_tokens_and_features():
    x = torch.tensor([[[1.0, 5.0, 2.0], [4.0, 0.0, 3.0], [9.0, 1.0, 1.0]]])  # (1, N=3, D=3)
    tok = down("latent", axis="tokens")(x, 2.0, training=True)
    assert tok[0].tolist() == [[4, 5, 3], [4, 5, 3], [9, 1, 1]]
    feat = down("latent", axis="features")(x, 2.0, training=True)
    assert feat[0].tolist() == [[5, 5, 2], [4, 4, 3], [9, 9, 1]]
    assert tok.shape == feat.shape == x.shape


def test_gradient_goes_to_each_blocks_maximum():
    x = torch.tensor([[[3.0, 1.0, 0.0, 2.0]]], requires_grad=True)
    y = down("latent", axis="features")(x, 2.0, training=True)  # [3, 3, 2, 2]
    y.sum().backward()
    assert x.grad[0, 0].tolist() == [2.0, 0.0, 0.0, 2.0]


def test_uint8_stays_uint8():
    x = torch.randint(0, 256, (1, 3, 8, 8), dtype=torch.uint8)
    y = down("pixel")(x, 4.0, training=True)
    assert y.dtype == torch.uint8
    assert torch.equal(y, down("pixel")(x.float(), 4.0, training=True).to(torch.uint8))


def test_non_finite_sigma_is_rejected():
    with pytest.raises(ValueError, match="finite"):
        down("pixel")(torch.rand(1, 1, 4, 4), float("inf"), training=True)
