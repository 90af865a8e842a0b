"""Fixtures: a tiny dataset (factr_act.synthetic, written with factr's DatasetWriter), the plugin registry,
and `make_job` to compose a validated train job on it."""

from __future__ import annotations

import pytest
import torch

from factr_act.synthetic import write_synthetic_dataset
from factr_api.config import validate_job
from factr_api.plugins import make_plugin_manager

TINY_POLICY = {
    "type": "act", "preset": "cpu",
    "vision": {"type": "vit", "size": "tiny", "depth": 1, "image_size": 32, "tokens": "patch"},
    "d_model": 32, "n_heads": 2, "enc_layers": 1, "dec_layers": 1, "ff_dim": 64, "dropout": 0.0,
    "chunk_size": 5, "force_hidden": 32,
}


def _make_job(registry, dataset, output, policy=None, curriculum=None, **train):
    data = {
        "job": "train", "seed": 3, "output_dir": str(output),
        "train": {"policy": {**TINY_POLICY, **(policy or {})}, "dataset": str(dataset), "output": str(output),
                  "steps": 20, "batch_size": 8, "warmup_steps": 2, "log_every": 5, "val_every": 10,
                  "checkpoint_every": 10, "val_fraction": 0.25, "tensorboard": False, **train},
    }
    if curriculum is not None:
        data["train"]["curriculum"] = curriculum
    return validate_job(data, registry)


# Tiny models run fastest single-threaded; on a shared 2-core machine extra threads only contend.
torch.set_num_threads(1)


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    return write_synthetic_dataset(tmp_path_factory.mktemp("ds") / "tiny")


@pytest.fixture(scope="session")
def registry():
    return make_plugin_manager().registry


@pytest.fixture
def make_job():
    return _make_job


@pytest.fixture
def write_dataset():
    return write_synthetic_dataset


@pytest.fixture(scope="session")
def tiny_checkpoint(tiny_dataset, registry, tmp_path_factory):
    """A checkpoint of a few training steps on the tiny dataset (chunk 5, force on)."""
    from factr_act.trainer import Trainer

    out = tmp_path_factory.mktemp("ckpt")
    job = _make_job(registry, tiny_dataset, out, steps=6, val_fraction=0.0)
    return Trainer(job, registry, tiny_dataset, out).run()
