"""Tensor kernels behind the operators: Gaussian blur and max-pool + nearest along one axis.

Blur along an axis of length n is a product with an n x n matrix M whose row i holds the Gaussian taps centred on
i, with the taps that fall outside 0..n-1 folded back onto the samples the padding mode repeats there. This is
exactly "pad (reflect or replicate), then convolve", for any sigma (the padding may be wider than the signal),
and one matmul is much faster on CPU than a long 1-D convolution (about 16x at 32 x 3 x 128 x 128, measured when
choosing it) and costs the same for every sigma.
"""

from __future__ import annotations

import math
from functools import lru_cache

import torch
import torch.nn.functional as F

from factr_curriculum.scale import blur_radius


def padded_index(n: int, radius: int, padding: str, device="cpu") -> torch.Tensor:
    """For positions -radius .. n-1+radius, the in-range sample the padding puts there (int64, length n+2r)."""
    pos = torch.arange(-radius, n + radius, dtype=torch.int64, device=device)
    if n == 1:
        return torch.zeros_like(pos)
    if padding == "replicate":
        return pos.clamp(0, n - 1)
    if padding == "reflect":  # d c b | a b c d | c b a: period 2 (n - 1), the edge sample is not repeated
        period = 2 * (n - 1)
        folded = pos.remainder(period)
        return torch.where(folded >= n, period - folded, folded)
    raise ValueError(f"unknown padding '{padding}' (valid: reflect, replicate)")


def gaussian_taps(sigma: float, truncate: float = 3.0, device="cpu") -> torch.Tensor:
    """The sampled Gaussian exp(-i^2 / (2 sigma^2)), |i| <= ceil(truncate sigma), normalised to sum 1 (float64).

    Normalising the sampled taps (rather than using the continuous 1 / (sqrt(2 pi) sigma)) keeps the mean
    brightness exactly; the two agree to < 1e-6 for sigma >= 1."""
    radius = blur_radius(sigma, truncate)
    i = torch.arange(-radius, radius + 1, dtype=torch.float64, device=device)
    taps = torch.exp(-(i * i) / (2.0 * sigma * sigma))
    return taps / taps.sum()


@lru_cache(maxsize=64)
def _blur_matrix(n: int, sigma: float, truncate: float, padding: str, dtype: torch.dtype, device: torch.device):
    # A normal tensor even when first built under inference_mode: the cached matrix is later saved for backward.
    with torch.inference_mode(False), torch.no_grad():
        return _build_blur_matrix(n, sigma, truncate, padding, dtype, device)


def _build_blur_matrix(n, sigma, truncate, padding, dtype, device) -> torch.Tensor:
    # Built on the target device: a continuously decaying sigma misses the cache every step, and a host-to-GPU
    # copy per step could stall the training stream.
    taps = gaussian_taps(sigma, truncate, device=device)
    radius = (taps.numel() - 1) // 2
    index = padded_index(n, radius, padding, device=device)
    # row i reads padded positions i .. i + 2r, i.e. samples index[i : i + 2r + 1]
    cols = index.unfold(0, 2 * radius + 1, 1)  # (n, 2r + 1)
    matrix = torch.zeros(n, n, dtype=torch.float64, device=device)
    matrix.scatter_add_(1, cols, taps.expand(n, -1).contiguous())
    return matrix.to(dtype)


def blur_matrix(n: int, sigma: float, *, truncate: float = 3.0, padding: str = "reflect",
                dtype: torch.dtype = torch.float32, device="cpu") -> torch.Tensor:
    """M (n x n) with (M @ v) = v padded and convolved with the normalised Gaussian. Rows sum to 1."""
    if not (sigma > 0.0 and math.isfinite(sigma)):
        raise ValueError(f"sigma must be a positive finite number, got {sigma}")
    return _blur_matrix(int(n), float(sigma), float(truncate), padding, dtype, torch.device(device))


def _work_dtype(x: torch.Tensor) -> torch.dtype:
    return x.dtype if x.is_floating_point() else torch.float32


def _back_to(y: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    """Return integer images (uint8 pixels) in their own dtype, rounded and clipped to its range."""
    if like.is_floating_point():
        return y
    info = torch.iinfo(like.dtype)
    return y.round().clamp(info.min, info.max).to(like.dtype)


def blur_axes(x: torch.Tensor, sigma: float, axes: tuple[int, ...], *, truncate: float, padding: str):
    """Separable Gaussian blur of `x` along each of `axes` (negative indices, e.g. (-2, -1) for H and W)."""
    y = x if x.is_floating_point() else x.to(torch.float32)
    for axis in axes:
        m = blur_matrix(y.shape[axis], sigma, truncate=truncate, padding=padding, dtype=y.dtype, device=y.device)
        if axis == -1:
            y = torch.matmul(y, m.transpose(0, 1))
        elif axis == -2:
            y = torch.matmul(m, y)
        else:  # pragma: no cover - the operators only use the last two axes
            raise ValueError(f"blur along axis {axis} is not supported; use -1 or -2")
    return _back_to(y, x)


def maxpool_nearest_2d(x: torch.Tensor, k: int) -> torch.Tensor:
    """(..., H, W): max over k x k blocks (stride k; the last block in a row/column may be partial), each block
    then filled with its maximum (nearest interpolation back to H x W). The kernel is clipped to the size."""
    h, w = x.shape[-2], x.shape[-1]
    kh, kw = min(k, h), min(k, w)
    if kh == 1 and kw == 1:
        return x
    y = x.reshape(-1, 1, h, w).to(_work_dtype(x))
    pooled = F.max_pool2d(y, kernel_size=(kh, kw), stride=(kh, kw), ceil_mode=True)
    up = pooled.repeat_interleave(kh, dim=-2)[..., :h, :].repeat_interleave(kw, dim=-1)[..., :w]
    return _back_to(up.reshape(x.shape), x)


def maxpool_nearest_1d(x: torch.Tensor, k: int, axis: int) -> torch.Tensor:
    """(..., N, D): max over blocks of k along `axis` (-2 tokens, -1 features), then nearest back to the size.

    Pooled as a (k x 1) or (1 x k) 2-D pooling of the (N, D) grid, so neither axis needs a transposed copy."""
    if axis not in (-1, -2):
        raise ValueError(f"axis must be -1 or -2, got {axis}")
    n_tok, n_feat = x.shape[-2], x.shape[-1]
    k = min(k, x.shape[axis])
    if k == 1:
        return x
    window = (k, 1) if axis == -2 else (1, k)
    y = x.reshape(-1, 1, n_tok, n_feat).to(_work_dtype(x))
    pooled = F.max_pool2d(y, kernel_size=window, stride=window, ceil_mode=True)
    up = pooled.repeat_interleave(k, dim=axis).narrow(axis, 0, x.shape[axis])
    return _back_to(up.reshape(x.shape), x)
