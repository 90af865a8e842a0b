"""Gaussian blur against analytic results and an independent reference (scipy.ndimage)."""

import math

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from factr_curriculum.config import BlurOperatorConfig  # noqa: E402
from factr_curriculum.kernels import blur_matrix, gaussian_taps, padded_index  # noqa: E402
from factr_curriculum.operators import BlurOperator  # noqa: E402


def sampled_gaussian(sigma, radius):
    i = np.arange(-radius, radius + 1, dtype=np.float64)
    g = np.exp(-(i**2) / (2 * sigma**2))
    return g / g.sum()


def blur(space="pixel", **kw):
    return BlurOperator(BlurOperatorConfig(space=space, **kw))


@pytest.mark.parametrize("sigma", [0.5, 1.0, 2.3, 4.0])
def test_pixel_delta_gives_the_sampled_2d_gaussian(sigma):
    r = math.ceil(3 * sigma)
    n = 2 * r + 9  # the kernel fits inside: no border effect at the centre
    x = torch.zeros(1, 1, n, n, dtype=torch.float64)
    c = n // 2
    x[0, 0, c, c] = 1.0
    y = blur("pixel")(x, sigma, training=True)[0, 0].numpy()
    g = sampled_gaussian(sigma, r)
    expected = np.zeros((n, n))
    expected[c - r : c + r + 1, c - r : c + r + 1] = np.outer(g, g)  # G(x, y) = g(x) g(y), normalised
    np.testing.assert_allclose(y, expected, atol=1e-15)
    # kernel size 2 ceil(3 sigma) + 1: nothing outside the radius, the Gaussian's value at the radius inside
    assert y[c, c + r] > 0 and y[c, c + r + 1] == 0.0


def test_delta_matches_the_continuous_density_for_moderate_sigma():
    """The paper writes g(x) = exp(-x^2 / 2 sigma^2) / (sqrt(2 pi) sigma); the normalised samples agree."""
    sigma = 3.0
    x = torch.zeros(1, 41, 1, dtype=torch.float64)
    x[0, 20, 0] = 1.0
    y = blur("latent", axis="tokens")(x, sigma, training=True)[0, :, 0].numpy()
    i = np.arange(41) - 20
    density = np.exp(-(i**2) / (2 * sigma**2)) / (math.sqrt(2 * math.pi) * sigma)
    density[np.abs(i) > 9] = 0.0
    np.testing.assert_allclose(y, density, rtol=3e-3, atol=1e-12)


@pytest.mark.parametrize("axis, dim", [("tokens", 1), ("features", 2)])
def test_latent_blurs_only_along_its_axis(axis, dim):
    sigma = 1.7
    x = torch.zeros(2, 21, 25, dtype=torch.float64)
    x[:, 10, 12] = 1.0
    y = blur("latent", axis=axis)(x, sigma, training=True)
    r = math.ceil(3 * sigma)
    g = torch.from_numpy(sampled_gaussian(sigma, r))
    line = y[0, :, 12] if dim == 1 else y[0, 10, :]
    centre = 10 if dim == 1 else 12
    torch.testing.assert_close(line[centre - r : centre + r + 1], g, atol=1e-15, rtol=0)
    assert torch.count_nonzero(y[0]) == 2 * r + 1  # the other axis is untouched


def test_latent_default_axis_is_features():
    assert blur("latent").axis == "features"


@pytest.mark.parametrize("padding, mode", [("reflect", "mirror"), ("replicate", "nearest")])
@pytest.mark.parametrize("sigma", [0.8, 2.0, 5.5])
def test_matches_scipy_gaussian_filter_with_the_same_border(padding, mode, sigma):
    ndimage = pytest.importorskip("scipy.ndimage")
    rng = np.random.default_rng(1)
    img = rng.random((2, 3, 19, 26))
    y = blur("pixel", padding=padding)(torch.from_numpy(img), sigma, training=True).numpy()
    r = math.ceil(3 * sigma)
    ref = ndimage.gaussian_filter(img, sigma=(0, 0, sigma, sigma), mode=mode, radius=(0, 0, r, r))
    np.testing.assert_allclose(y, ref, atol=1e-12)


@pytest.mark.parametrize("padding", ["reflect", "replicate"])
def test_constant_image_is_not_darkened_at_the_borders(padding):
    x = torch.full((1, 3, 32, 32), 200.0)
    y = blur("pixel", padding=padding)(x, 6.0, training=True)
    torch.testing.assert_close(y, x, atol=1e-3, rtol=0)
    # zero padding would have lost this much at a corner (a quarter of the kernel's mass is inside)
    corner_if_zero_padded = 200.0 * sum(sampled_gaussian(6.0, 18)[18:]) ** 2
    assert y[0, 0, 0, 0] - corner_if_zero_padded > 100.0


def test_reflect_and_replicate_borders_by_hand():
    """Radius-1 kernel on [0, 1, 2, 3]: reflect pads 1 | ... | 2, replicate pads 0 | ... | 3."""
    sigma = 0.3  # ceil(0.9) = 1 tap each side
    w = sampled_gaussian(sigma, 1)  # [a, b, a]
    x = torch.tensor([[[0.0, 1.0, 2.0, 3.0]]], dtype=torch.float64)
    refl = blur("latent", padding="reflect")(x, sigma, training=True)[0, 0].numpy()
    repl = blur("latent", padding="replicate")(x, sigma, training=True)[0, 0].numpy()
    a, b = w[0], w[1]
    np.testing.assert_allclose(refl, [a * 1 + b * 0 + a * 1, 1, 2, a * 2 + b * 3 + a * 2], atol=1e-15)
    np.testing.assert_allclose(repl, [a * 0 + b * 0 + a * 1, 1, 2, a * 2 + b * 3 + a * 3], atol=1e-15)


def test_padding_wider_than_the_signal_keeps_folding():
    # reflect on n = 3 has period 4: positions -4..6 -> 0 1 2 1 0 1 2 1 0 1 2
    assert padded_index(3, 4, "reflect").tolist() == [0, 1, 2, 1, 0, 1, 2, 1, 0, 1, 2]
    assert padded_index(3, 2, "replicate").tolist() == [0, 0, 0, 1, 2, 2, 2]
    assert padded_index(1, 2, "reflect").tolist() == [0, 0, 0, 0, 0]


def test_huge_sigma_flattens_towards_the_mean():
    rng = np.random.default_rng(2)
    x = torch.from_numpy(rng.random((1, 1, 16, 16)))
    y = blur("pixel")(x, 200.0, training=True)
    assert float(y.std()) < 1e-3 * float(x.std())
    assert abs(float(y.mean()) - float(x.mean())) < 0.05


def test_blur_matrix_rows_sum_to_one_and_taps_are_normalised():
    for n, s in [(1, 2.0), (5, 0.7), (64, 3.3), (10, 40.0)]:
        m = blur_matrix(n, s, dtype=torch.float64)
        torch.testing.assert_close(m.sum(1), torch.ones(n, dtype=torch.float64))
        assert (m >= 0).all()
    assert gaussian_taps(2.0).numel() == 2 * 6 + 1
    assert float(gaussian_taps(2.0).sum()) == pytest.approx(1.0, abs=1e-15)


def test_uint8_images_come_back_uint8_rounded():
    rng = np.random.default_rng(3)
    img = torch.from_numpy(rng.integers(0, 256, (2, 3, 12, 12), dtype=np.uint8))
    op = blur("pixel")
    y = op(img, 1.5, training=True)
    assert y.dtype == torch.uint8
    ref = op(img.double(), 1.5, training=True).round()
    assert (y.double() - ref).abs().max() <= 1.0  # float32 vs float64 rounding at .5


def test_blur_is_linear_so_its_gradient_is_the_transposed_blur():
    op = blur("pixel")
    x = torch.zeros(1, 1, 9, 9, dtype=torch.float64, requires_grad=True)
    y = op(x, 1.0, training=True)
    probe = torch.zeros_like(y)
    probe[0, 0, 0, 4] = 1.0  # gradient of one border output
    (y * probe).sum().backward()
    mh = blur_matrix(9, 1.0, dtype=torch.float64)
    expected = torch.outer(mh[0], mh[4])  # d y[0,4] / d x[i,j] = Mh[0,i] Mw[4,j]
    torch.testing.assert_close(x.grad[0, 0], expected)


def test_leading_dimensions_are_free():
    x = torch.rand(2, 2, 3, 10, 12)  # (B, cameras, C, H, W)
    y = blur("pixel")(x, 1.2, training=True)
    torch.testing.assert_close(y[1, 0], blur("pixel")(x[1, 0], 1.2, training=True))


def test_rejects_non_tensors_and_vectors():
    with pytest.raises(TypeError):
        blur("pixel")(np.zeros((1, 3, 8, 8)), 1.0, training=True)
    with pytest.raises(ValueError, match="expects"):
        blur("latent")(torch.zeros(8), 1.0, training=True)


def test_a_matrix_first_built_under_inference_mode_still_trains():
    op = blur("latent", axis="tokens")
    with torch.inference_mode():
        op(torch.rand(2, 11, 4), 1.37, training=True)  # caches the 11 x 11 matrix for sigma 1.37
    x = torch.rand(2, 11, 4, requires_grad=True)
    op(x, 1.37, training=True).sum().backward()
    assert x.grad is not None and torch.isfinite(x.grad).all()
