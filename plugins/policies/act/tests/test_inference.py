"""Inference from a checkpoint: ACT temporal ensembling, open-loop chunks, attention recording, plots."""

import numpy as np
import pytest

from factr_act.plots import attention_series, plot_attention, plot_torque_norm
from factr_act.policy import ActPolicy, ensemble
from factr_api.data import DatasetReader
from factr_api.errors import FactrError
from factr_api.testing.conformance import PolicyConformance

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def observations(dataset, n):
    ep = DatasetReader(dataset).episode(0)
    return [{k: v[t] for k, v in ep.items()} for t in range(n)]


def test_ensemble_weights_are_exp_minus_k_i():
    preds = [np.array([0.0]), np.array([1.0]), np.array([2.0])]  # oldest first
    w = np.exp(-0.5 * np.arange(3))
    assert ensemble(preds, 0.5)[0] == pytest.approx(float((w * [0, 1, 2]).sum() / w.sum()))
    assert ensemble(preds, 0.0)[0] == pytest.approx(1.0)


def test_temporal_ensembling_combines_every_chunk_that_covers_the_step(tiny_checkpoint, tiny_dataset):
    policy = ActPolicy.load(str(tiny_checkpoint))
    policy.configure_execution(mode="ensemble", ensemble_k=0.3)
    obs = observations(tiny_dataset, 7)
    chunks = [policy.predict_chunk(o) for o in obs]  # the model is deterministic in eval mode
    policy.reset()
    k = policy.config.chunk_size
    for t, o in enumerate(obs):
        action = policy.act(o)
        covering = [chunks[s][t - s] for s in range(max(0, t - k + 1), t + 1)]  # oldest first
        np.testing.assert_allclose(action, ensemble(covering, 0.3), rtol=1e-6, atol=1e-7)
    assert action.shape == (policy.spec.action_dim,)
    assert len(policy.attention_history) == 7 and all(h["queried"] for h in policy.attention_history)


def test_open_loop_executes_the_chunk_then_requeries(tiny_checkpoint, tiny_dataset):
    policy = ActPolicy.load(str(tiny_checkpoint))
    policy.configure_execution(mode="open_loop", open_loop_steps=3)
    obs = observations(tiny_dataset, 6)
    first, second = policy.predict_chunk(obs[0]), policy.predict_chunk(obs[3])
    policy.reset()
    actions = [policy.act(o) for o in obs]
    np.testing.assert_allclose(actions[:3], first[:3], atol=1e-7)
    np.testing.assert_allclose(actions[3:], second[:3], atol=1e-7)
    assert [h["queried"] for h in policy.attention_history] == [True, False, False, True, False, False]
    policy.reset()
    assert policy.attention_history == [] and policy.last_attention is None


def test_attention_is_recorded_and_plotted(tiny_checkpoint, tiny_dataset, tmp_path):
    policy = ActPolicy.load(str(tiny_checkpoint))
    obs = observations(tiny_dataset, 5)
    for o in obs:
        policy.act(o)
    last = policy.last_attention
    assert set(last) >= {"vision", "force", "layers"}
    assert last["vision"] + last["force"] == pytest.approx(1.0, abs=1e-5)
    series = attention_series(policy.attention_history)
    assert series["force"].shape == (5,) and np.allclose(series["force"] + series["vision"], 1.0, atol=1e-5)
    png = plot_attention(policy.attention_history, tmp_path / "attn.png", dt=0.1)
    efforts = np.stack([o["observation.effort"] for o in obs])
    png2 = plot_torque_norm(efforts, tmp_path / "tau.png", dt=0.1)
    for p in (png, png2):
        assert p.read_bytes()[:8] == PNG_MAGIC and p.stat().st_size > 5000
    with pytest.raises(ValueError, match="arm_dofs"):
        plot_torque_norm(efforts, tmp_path / "bad.png", arm_dofs=[2, 2])


def test_missing_observation_feature_is_a_clear_error(tiny_checkpoint, tiny_dataset):
    policy = ActPolicy.load(str(tiny_checkpoint))
    obs = observations(tiny_dataset, 1)[0]
    del obs["observation.effort"]
    with pytest.raises(FactrError, match="observation.effort"):
        policy.act(obs)
    assert policy.needs_effort


def test_loading_a_non_checkpoint_is_a_clear_error(tmp_path):
    bad = tmp_path / "x.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(FactrError, match="cannot read checkpoint"):
        ActPolicy.load(str(bad))
    with pytest.raises(FactrError, match="not found"):
        ActPolicy.load(str(tmp_path / "missing.pt"))


class TestActPolicyContract(PolicyConformance):
    policy_class = ActPolicy
    action_dim = 3

    @pytest.fixture(autouse=True)
    def _inputs(self, tiny_checkpoint, tiny_dataset):
        self.checkpoint, self.dataset = tiny_checkpoint, tiny_dataset

    def make_checkpoint(self, tmp_path):
        return self.checkpoint

    def observation(self):
        return observations(self.dataset, 1)[0]
