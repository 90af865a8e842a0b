"""The plain-torch ViT loads timm- and MAE-format checkpoints written with random weights."""

import pytest
import torch

from factr_act.config import ViTEncoderConfig
from factr_act.vision.vit import ViTEncoder, sincos_2d
from factr_api.errors import FactrError
from factr_api.testing.conformance import VisionEncoderConformance


def timm_state_dict(dim=192, depth=2, heads=3, grid=14, num_classes=10, seed=0):
    """The key names and shapes timm's vit_tiny_patch16_224 uses (written out here, independent of our model)."""
    g = torch.Generator().manual_seed(seed)
    r = lambda *shape: torch.randn(*shape, generator=g)  # noqa: E731
    sd = {"cls_token": r(1, 1, dim), "pos_embed": r(1, 1 + grid * grid, dim),
          "patch_embed.proj.weight": r(dim, 3, 16, 16), "patch_embed.proj.bias": r(dim),
          "norm.weight": r(dim), "norm.bias": r(dim), "head.weight": r(num_classes, dim), "head.bias": r(num_classes)}
    for i in range(depth):
        p = f"blocks.{i}."
        sd.update({p + "norm1.weight": r(dim), p + "norm1.bias": r(dim),
                   p + "attn.qkv.weight": r(3 * dim, dim), p + "attn.qkv.bias": r(3 * dim),
                   p + "attn.proj.weight": r(dim, dim), p + "attn.proj.bias": r(dim),
                   p + "norm2.weight": r(dim), p + "norm2.bias": r(dim),
                   p + "mlp.fc1.weight": r(4 * dim, dim), p + "mlp.fc1.bias": r(4 * dim),
                   p + "mlp.fc2.weight": r(dim, 4 * dim), p + "mlp.fc2.bias": r(dim)})
    return sd


def test_timm_checkpoint_loads_and_is_used(tmp_path):
    sd = timm_state_dict()
    path = tmp_path / "vit_tiny.pth"
    torch.save(sd, path)
    vit = ViTEncoder(ViTEncoderConfig(size="tiny", depth=2, image_size=224, pretrained=path))
    own = vit.state_dict()
    for name, tensor in own.items():
        assert torch.equal(tensor, sd[name]), name
    # the loaded weights change the output (vs a random-init encoder)
    x = torch.randn(1, 3, 224, 224)
    fresh = ViTEncoder(ViTEncoderConfig(size="tiny", depth=2, image_size=224))
    assert not torch.allclose(vit(x), fresh(x))


def test_mae_checkpoint_drops_decoder_and_resizes_positions(tmp_path):
    sd = timm_state_dict(depth=3)
    sd.update({"decoder_embed.weight": torch.randn(128, 192), "decoder_pos_embed": torch.randn(1, 197, 128),
               "mask_token": torch.randn(1, 1, 128), "decoder_blocks.0.norm1.weight": torch.randn(128)})
    path = tmp_path / "mae.pth"
    torch.save({"model": {"module." + k: v for k, v in sd.items()}, "epoch": 7}, path)
    # 96 px -> a 6x6 patch grid; depth 2 keeps the first two of the checkpoint's three blocks
    vit = ViTEncoder(ViTEncoderConfig(size="tiny", depth=2, image_size=96, pretrained=path, tokens="patch"))
    assert vit.pos_embed.shape == (1, 37, 192)
    assert torch.equal(vit.pos_embed[0, 0], sd["pos_embed"][0, 0])  # class slot kept
    assert torch.equal(vit.blocks[1].mlp.fc2.weight, sd["blocks.1.mlp.fc2.weight"])
    out = vit(torch.randn(2, 3, 96, 96))
    assert out.shape == (2, 36, 192) and vit.num_tokens(96, 96) == 36


def test_position_resize_is_identity_at_the_same_size():
    from factr_act.vision.vit import resize_pos_embed

    pos = torch.randn(1, 1 + 49, 16)
    assert torch.allclose(resize_pos_embed(pos, 7, 7), pos, atol=1e-5)


def test_size_mismatch_is_a_clear_error(tmp_path):
    path = tmp_path / "small.pth"
    torch.save(timm_state_dict(dim=384, heads=6, depth=1), path)
    with pytest.raises(FactrError, match="size the checkpoint was trained with"):
        ViTEncoder(ViTEncoderConfig(size="tiny", depth=1, pretrained=path))
    torch.save({"model": {"weight": torch.zeros(3)}}, tmp_path / "other.pth")
    with pytest.raises(FactrError, match="not a ViT checkpoint"):
        ViTEncoder(ViTEncoderConfig(size="tiny", depth=1, pretrained=tmp_path / "other.pth"))
    with pytest.raises(FactrError, match="no checkpoint file"):
        ViTEncoder(ViTEncoderConfig(size="tiny", depth=1, pretrained=tmp_path / "missing.pth"))


def test_class_token_output_and_sincos_positions():
    vit = ViTEncoder(ViTEncoderConfig(size="tiny", depth=1, image_size=32, tokens="cls"))
    assert vit(torch.randn(3, 3, 32, 32)).shape == (3, 1, 192) and vit.num_tokens(32, 32) == 1
    pos = sincos_2d(8, 2)  # quarter = 2: omega = [1, 1/100]
    # position (row 0, col 1): column half is [sin(1), sin(0.01), cos(1), cos(0.01)], row half is sin/cos(0)
    expected = torch.tensor([0.8414710, 0.0099998, 0.5403023, 0.99995, 0.0, 0.0, 1.0, 1.0])
    assert torch.allclose(pos[1], expected, atol=1e-5)
    assert not vit.pos_embed.requires_grad


def test_timm_encoder_without_timm_is_a_clear_error():
    pytest.importorskip("torch")
    try:
        import timm  # noqa: F401
        pytest.skip("timm is installed here")
    except ImportError:
        pass
    from factr_act.config import TimmEncoderConfig
    from factr_act.vision.timm_encoder import TimmEncoder

    with pytest.raises(FactrError, match="pip install"):
        TimmEncoder(TimmEncoderConfig())


class TestViTContract(VisionEncoderConformance):
    image_size = (64, 64)

    def make(self):
        return ViTEncoder(ViTEncoderConfig(size="tiny", depth=1, image_size=64))


class TestViTClassTokenContract(VisionEncoderConformance):
    image_size = (32, 32)

    def make(self):
        return ViTEncoder(ViTEncoderConfig(size="tiny", depth=1, image_size=32, tokens="cls"))
