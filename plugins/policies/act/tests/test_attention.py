"""The decoder cross-attention split into vision and force parts (α_V, α_F)."""

import math

import numpy as np
import torch

from factr_act.config import ActPolicyConfig
from factr_act.model.act_model import ActModel
from factr_act.model.transformer import MultiHeadAttention, split_attention
from factr_act.preprocess import FeatureSpec


def test_split_matches_a_hand_computed_case():
    # one head, d = 2, identity projections: weights = softmax(q k^T / sqrt(2))
    attn = MultiHeadAttention(2, 1, dropout=0.0).eval()
    with torch.no_grad():
        for lin in (attn.q, attn.k, attn.v, attn.out):
            lin.weight.copy_(torch.eye(2))
            lin.bias.zero_()
    query = torch.tensor([[[1.0, 0.0], [0.0, 2.0]]])                 # 2 action tokens
    memory = torch.tensor([[[1.0, 1.0], [2.0, 0.0], [0.0, 3.0]]])    # 2 vision tokens, then 1 force token
    with torch.no_grad():
        _, weights = attn(query, memory, memory, need_weights=True)
    # by hand: scores q0 = [1, 2, 0]/sqrt2, q1 = [2, 0, 6]/sqrt2
    rows = []
    for scores in ([1, 2, 0], [2, 0, 6]):
        e = [math.exp(s / math.sqrt(2)) for s in scores]
        rows.append([v / sum(e) for v in e])
    assert np.allclose(weights[0, 0].numpy(), rows, atol=1e-6)
    split = split_attention(weights, {"vision": slice(0, 2), "force": slice(2, 3)})
    alpha_f = (rows[0][2] + rows[1][2]) / 2
    assert math.isclose(float(split["force"][0]), alpha_f, rel_tol=1e-6)
    assert math.isclose(float(split["vision"][0]), 1 - alpha_f, rel_tol=1e-6)


def test_split_of_the_full_model_sums_to_one_per_layer():
    cfg = ActPolicyConfig(preset="cpu", vision={"type": "vit", "depth": 1, "image_size": 32}, d_model=32,
                          n_heads=4, enc_layers=1, dec_layers=3, ff_dim=32, chunk_size=4, force_hidden=16,
                          include_joint_state=True)
    spec = FeatureSpec(cameras=["a", "b"], image_size=32, action_dim=2, effort_dim=3, state_dim=2,
                       low_dim=["effort", "state"])
    model = ActModel(cfg, spec).eval()
    inputs = {"images": {"a": torch.rand(2, 3, 32, 32), "b": torch.rand(2, 3, 32, 32)},
              "effort": torch.randn(2, 3), "state": torch.randn(2, 2)}
    out = model(inputs)
    assert out.actions.shape == (2, 4, 2)
    assert out.segments["vision"] == slice(0, 8) and out.segments["force"] == slice(8, 9)
    assert len(out.cross_attention) == 3
    for layer in range(3):
        assert out.cross_attention[layer].shape == (2, 4, 4, 10)  # (B, heads, queries, memory tokens)
        split = out.attention_split(layer)
        total = split["vision"] + split["force"] + split["state"]
        assert torch.allclose(total, torch.ones(2), atol=1e-5)
        assert bool((split["force"] > 0).all())


def test_force_changes_the_actions_only_when_used():
    base = dict(preset="cpu", vision={"type": "vit", "depth": 1, "image_size": 32}, d_model=32, n_heads=2,
                enc_layers=1, dec_layers=1, ff_dim=32, chunk_size=3, force_hidden=16, dropout=0.0)
    spec = FeatureSpec(cameras=["a"], image_size=32, action_dim=2, effort_dim=3, low_dim=["effort"])
    images = {"a": torch.rand(1, 3, 32, 32)}
    for conditioning in ("token", "adanorm"):
        torch.manual_seed(0)
        model = ActModel(ActPolicyConfig(**base, force_conditioning=conditioning), spec).eval()
        a = model({"images": images, "effort": torch.zeros(1, 3)}).actions
        b = model({"images": images, "effort": torch.full((1, 3), 3.0)}).actions
        assert not torch.allclose(a, b)
    vision_only = ActModel(ActPolicyConfig(**base, use_force=False),
                           FeatureSpec(cameras=["a"], image_size=32, action_dim=2)).eval()
    out = vision_only({"images": images})
    assert "force" not in out.segments
    assert torch.allclose(out.attention_split(0)["vision"], torch.ones(1))
