"""The NTK analysis script measures what docs/ntk.md claims: the blurred kernel collapses to rank 1 and blur moves
the learning signal to the force encoder."""

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")

SCRIPT = Path(__file__).resolve().parents[2] / "analysis" / "ntk.py"


def _load():
    spec = importlib.util.spec_from_file_location("factr_ntk_analysis", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while the class is created
    spec.loader.exec_module(module)
    return module


ntk = _load()


def test_blur_limit_keeps_only_the_mean_and_small_sigma_changes_little():
    rng = np.random.default_rng(1)
    images = ntk.natural_images(4, 16, rng)
    limit = ntk.blur(images, math.inf)
    assert np.allclose(limit, images.mean(axis=(1, 2), keepdims=True))
    assert np.allclose(ntk.blur(images, 0.0), images)
    # the mean is preserved at every scale (the Gaussian's DC gain is 1)
    assert np.allclose(ntk.blur(images, 3.0).mean(axis=(1, 2)), images.mean(axis=(1, 2)))
    assert np.abs(ntk.blur(images, 0.3) - images).max() < np.abs(ntk.blur(images, 3.0) - images).max()


def test_kernel_collapses_to_rank_one():
    rng = np.random.default_rng(0)
    images = ntk.natural_images(24, 12, rng)
    rows = ntk.kernel_collapse(images, width=64, seed=0, sigmas=(0.0, 1.0, 4.0, math.inf))
    ranks = [r["linear"]["effective_rank"] for r in rows]
    mlp_ranks = [r["mlp"]["effective_rank"] for r in rows]
    assert ranks[0] > 5 and mlp_ranks[0] > 5
    assert all(a >= b - 1e-9 for a, b in zip(ranks, ranks[1:])), ranks
    assert all(a >= b - 1e-6 for a, b in zip(mlp_ranks, mlp_ranks[1:])), mlp_ranks
    last = rows[-1]["linear"]
    assert last["effective_rank"] == pytest.approx(1.0, abs=1e-6)
    assert last["lambda_1"] == pytest.approx(last["limit_lambda"], rel=1e-9)
    assert last["brightness_alignment"] == pytest.approx(1.0, abs=1e-9)
    assert rows[-1]["mlp"]["effective_rank"] == pytest.approx(1.0, abs=1e-3)


def test_blur_moves_gradient_to_the_force_encoder():
    rng = np.random.default_rng(0)
    n = 24
    images = ntk.natural_images(n, 12, rng)
    tau, y = ntk.torque_dataset(n, 7, rng)
    test = (ntk.natural_images(n, 12, rng),) + ntk.torque_dataset(n, 7, rng)
    sharp, blurred = ntk.force_share(images, tau, y, test, width=64, steps=20, lr=0.5, seed=0,
                                     sigmas=(0.0, math.inf))
    assert blurred["kernel_force_share"] > sharp["kernel_force_share"] + 0.2
    assert blurred["grad_force_share_all"] > sharp["grad_force_share_all"] + 0.2
    assert 0.0 <= sharp["kernel_force_share"] <= 1.0
