"""How the scale sigma becomes an operator's parameters, and the decay shapes of the schedulers.

Plain Python (no torch) so configs, schedulers and docs can use it without the operators' imports.

The paper (FACTR, Sec. "Force-Attending Curriculum") calls sigma "a scale parameter (e.g. the standard deviation
of a Gaussian kernel or the kernel size of a max pooling operator)". So:

- blur: sigma is the standard deviation, in samples of the blurred axis (pixels, tokens or features). The kernel
  is the sampled Gaussian exp(-i^2 / (2 sigma^2)) for |i| <= ceil(truncate * sigma), normalised to sum 1; with the
  default truncate = 3 its size is 2 * ceil(3 sigma) + 1.
- downsample: sigma is the max-pooling kernel size (= its stride), rounded half up to a whole number:
  k = max(1, floor(sigma + 0.5)). k = 1 (sigma < 1.5) leaves the input unchanged.
"""

from __future__ import annotations

import math


def blur_radius(sigma: float, truncate: float = 3.0) -> int:
    """Half-width of the Gaussian kernel: taps run over -radius..radius, so the kernel has 2 * radius + 1 taps."""
    if sigma <= 0.0:
        return 0
    return int(math.ceil(truncate * sigma))


def downsample_factor(sigma: float) -> int:
    """The max-pooling kernel size (and stride) for scale `sigma`: sigma rounded half up, at least 1.

    Half-up rounding (not Python's round-half-even) so the factor never goes up while sigma goes down.
    """
    if not math.isfinite(sigma):
        raise ValueError(f"sigma must be finite for a downsample, got {sigma}")
    return max(1, int(math.floor(sigma + 0.5)))


# -- decay shapes: f(progress) with f(0) = 1, f(1) = 0, non-increasing -------------------------------------
# A scheduler's sigma is sigma_final + (sigma0 - sigma_final) * f(p), with p the progress through the decay span.


def linear_shape(p: float) -> float:
    """Paper: sigma_n = sigma0 (1 - n / N)."""
    return 1.0 - p


def cosine_shape(p: float) -> float:
    """Paper: sigma_n = sigma0 / 2 (1 + cos(n pi / N))."""
    return 0.5 * (1.0 + math.cos(math.pi * p))


def exponential_shape(p: float, rate: float) -> float:
    """The paper's sigma0 * alpha^n with a decaying alpha = exp(-rate / N) (the paper writes alpha > 1, which
    would grow; the decay is what it means), shifted and rescaled so it ends exactly at the final sigma:
    (exp(-rate p) - exp(-rate)) / (1 - exp(-rate)). At rate -> 0 this tends to the linear shape; for rate >= 5
    it differs from the unshifted exp(-rate p) by under 1 % of sigma0."""
    floor = math.exp(-rate)
    return (math.exp(-rate * p) - floor) / (1.0 - floor)


def step_shape(done: int, span: int, d_steps: int) -> float:
    """Paper: sigma_n = sigma0 (1 - floor(n / (N / d_steps)) / d_steps), computed in integers so the level
    changes exactly at multiples of N / d_steps: floor(n / (N / d)) == (n * d) // N."""
    return 1.0 - ((done * d_steps) // span) / d_steps
