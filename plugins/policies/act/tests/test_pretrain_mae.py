"""MAE pre-training (He et al. 2021): 75 % of the patches hidden from the encoder, the loss on the hidden ones
only, against per-patch normalised pixels; the loss falls; the written file loads through `vit`'s
`vision.pretrained` (decoder dropped, weights used); a resumed run ends exactly where an uninterrupted one does."""

import os
import sys

import numpy as np
import pytest
import torch

from factr_act.config import ViTEncoderConfig
from factr_act.pretrain.config import MaeModelConfig
from factr_act.pretrain.mae import MaeViT, patchify
from factr_act.vision.vit import ViTEncoder
from factr_api.errors import FactrError
from factr_api.plugins import make_plugin_manager

sys.path.insert(0, os.path.dirname(__file__))  # pretrain_helpers
from pretrain_helpers import tiny_config, validated  # noqa: E402

from factr_act.pretrain.train import lr_at, train_mae  # noqa: E402

TINY = MaeModelConfig(size="tiny", depth=1, decoder_dim=32, decoder_depth=1, decoder_heads=2)


def shapes(n=16, size=48, seed=0):
    """Images with structure to learn: a coloured background and a coloured rectangle, uint8 (n, H, W, 3)."""
    rng = np.random.default_rng(seed)
    out = np.zeros((n, size, size, 3), np.uint8)
    for i in range(n):
        out[i] = rng.integers(0, 256, 3)
        x0, y0 = rng.integers(0, size // 2, 2)
        w, h = rng.integers(size // 4, size // 2, 2)
        out[i, y0:y0 + h, x0:x0 + w] = rng.integers(0, 256, 3)
        out[i, :, :, 0] = np.clip(out[i, :, :, 0] + np.linspace(0, 60, size).astype(np.uint8), 0, 255)
    return out


@pytest.fixture(scope="module")
def registry():
    return make_plugin_manager().registry


def test_three_quarters_of_the_patches_are_hidden_and_only_they_count():
    model = MaeViT(TINY, 64)  # a 4x4 grid: 16 patches, 4 visible
    g = torch.Generator().manual_seed(0)
    kept, mask, restore = model.random_masking(3, g)
    assert kept.shape == (3, 4) and mask.sum(dim=1).tolist() == [12.0, 12.0, 12.0]
    for b in range(3):  # the kept patches are exactly the unmasked ones
        assert set(kept[b].tolist()) == set(torch.nonzero(mask[b] == 0).flatten().tolist())
    images = torch.rand(3, 3, 64, 64)
    assert model.encode(model.normalise(images), kept).shape == (3, 1 + 4, 192)  # class token + visible only
    # the loss, recomputed by hand from the paper's definition, with the model's own draws
    loss, pred, mask = model.loss_terms(images, torch.Generator().manual_seed(1))
    target = patchify(model.normalise(images), 16)
    target = (target - target.mean(-1, keepdim=True)) / (target.var(-1, keepdim=True) + 1e-6).sqrt()
    per_patch = ((pred - target) ** 2).mean(-1)
    assert torch.allclose(loss, per_patch[mask == 1].mean(), atol=1e-6)
    assert not torch.allclose(loss, per_patch.mean())  # the visible patches are left out


def test_learning_rate_warms_up_then_follows_a_cosine(registry, tmp_path):
    cfg = validated(registry, tiny_config(tmp_path, steps=110, warmup_steps=10, lr=1e-3, min_lr=1e-5)).train
    assert lr_at(0, cfg) == pytest.approx(1e-4) and lr_at(9, cfg) == pytest.approx(1e-3)
    assert lr_at(60, cfg) == pytest.approx(1e-5 + (1e-3 - 1e-5) * 0.5)  # half-way through the cosine
    assert lr_at(110, cfg) == pytest.approx(1e-5)


def test_mae_loss_falls_over_a_few_dozen_steps(registry, tmp_path):
    data = tiny_config(tmp_path, steps=40, lr=2e-3, warmup_steps=3)
    data["soup"]["image_size"] = 48
    data["train"].update(batch_size=8, checkpoint_every=40, crop_scale=[1.0, 1.0], hflip=False)
    cfg = validated(registry, data)
    train_mae(cfg, shapes())
    import json

    losses = json.loads((tmp_path / "run" / "loss.json").read_text())["loss"]
    assert len(losses) == 40
    first, last = np.mean(losses[:5]), np.mean(losses[-5:])
    # predicting nothing (zeros) scores ~1 against per-patch normalised pixels; learning goes well below
    assert first > 0.9 and last < 0.8, (first, last)  # measured here: 1.04 -> 0.70
    # the docs' held-out number: the same objective on images the run never saw (another seed), trained
    # weights against the same network untrained
    from factr_act.pretrain.pictures import heldout_loss

    unseen = shapes(n=24, size=48, seed=1)
    trained = heldout_loss(tmp_path / "run" / "mae.pt", unseen, batch=8)
    untrained = heldout_loss(tmp_path / "run" / "mae.pt", unseen, trained=False, batch=8)
    assert untrained > 0.9 and trained < untrained - 0.1, (trained, untrained)
    assert heldout_loss(tmp_path / "run" / "mae.pt", unseen, batch=8) == trained  # seeded masks: repeatable


def test_the_checkpoint_loads_through_vit_pretrained(registry, tmp_path):
    cfg = validated(registry, tiny_config(tmp_path, steps=4))
    path = train_mae(cfg, shapes(size=32))
    blob = torch.load(path, weights_only=True)  # plain tensors and data only
    torch.load(tmp_path / "run" / "resume.pt", weights_only=True)
    assert any(k.startswith("decoder_") for k in blob["model"]) and "mask_token" in blob["model"]
    trained = MaeViT(cfg.model, 32)
    trained.load_mae_state_dict(blob["model"])
    images = torch.rand(2, 3, 32, 32)
    # through the config the policy uses: vision: {type: vit, ..., pretrained: path}
    vision = registry.get("vision_encoder", "vit", "").config_cls(**blob["vision"], pretrained=path)
    vit = ViTEncoder(vision)
    with torch.no_grad():
        want = trained.encoder(images)
        assert torch.equal(vit(images), want)
        scratch = ViTEncoder(ViTEncoderConfig(**blob["vision"]))
        assert (scratch(images) - want).abs().max() > 1e-2  # the file's weights are what changed the output
    assert not any("decoder" in k or "mask_token" in k for k in vit.state_dict())


def test_resume_gives_the_uninterrupted_result(registry, tmp_path):
    images = shapes(size=32)
    whole = validated(registry, tiny_config(tmp_path / "whole", steps=6))
    train_mae(whole, images)

    class Crash(Exception):
        pass

    def crash_at_5(step, total, metrics):
        if step == 5:  # after the checkpoint of step 4: step 5's work is lost, as in a real crash
            raise Crash

    parts = validated(registry, tiny_config(tmp_path / "parts", steps=6))
    with pytest.raises(Crash):
        train_mae(parts, images, progress=crash_at_5)
    assert not (tmp_path / "parts" / "run" / "mae.pt").exists()
    train_mae(parts, images)
    a = torch.load(tmp_path / "whole" / "run" / "mae.pt", weights_only=True)
    b = torch.load(tmp_path / "parts" / "run" / "mae.pt", weights_only=True)
    assert a["step"] == b["step"] == 6
    for name, tensor in a["model"].items():
        assert torch.equal(tensor, b["model"][name]), name
    ra = torch.load(tmp_path / "whole" / "run" / "resume.pt", weights_only=True)
    rb = torch.load(tmp_path / "parts" / "run" / "resume.pt", weights_only=True)
    assert ra["losses"] == rb["losses"]
    other = validated(registry, tiny_config(tmp_path / "parts", steps=6, lr=5e-4))
    with pytest.raises(FactrError, match=r"other settings \(train\.lr 0\.001 -> 0\.0005\)"):
        train_mae(other, images)
