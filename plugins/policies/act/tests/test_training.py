"""Training: the loss falls on a tiny dataset, resume is exact, the curriculum never acts in eval mode, bad
input fails before training, and inference uses the training preprocessing."""

import numpy as np
import pytest
import torch

from factr_act.checkpoint import load_model_state, read_checkpoint
from factr_act.policy import ActPolicy
from factr_act.trainer import Trainer
from factr_api.data import DatasetReader, DatasetWriter
from factr_api.errors import ConfigError, FactrError

CURRICULUM = {"operator": {"type": "blur", "space": "pixel"}, "scheduler": {"type": "linear", "sigma0": 3.0}}


def needs_curriculum(registry):
    if not registry.has("curriculum_operator", "blur"):
        pytest.skip("needs the factr-curriculum plugin")


def test_overfits_a_tiny_dataset(registry, tiny_dataset, tmp_path, make_job):
    job = make_job(registry, tiny_dataset, tmp_path, steps=300, lr=1e-3, val_fraction=0.0, loss="mse",
                   augmentation={"random_resized_crop": False}, log_every=50, checkpoint_every=1000)
    trainer = Trainer(job, registry, tiny_dataset, tmp_path)
    final = trainer.run()
    h = np.array(trainer.history)
    assert h[:5].mean() / h[-5:].mean() > 10.0, (h[:5], h[-5:])
    assert final.name == "final.pt" and final.exists()


def test_resume_reproduces_the_uninterrupted_run(registry, tiny_dataset, tmp_path, make_job):
    needs_curriculum(registry)
    common = dict(steps=8, checkpoint_every=4, log_every=2, val_every=4, curriculum=CURRICULUM,
                  policy={"dropout": 0.1, "noise_aug": {"probability": 0.5, "level": 0.05}})
    full = Trainer(make_job(registry, tiny_dataset, tmp_path / "full", **common), registry, tiny_dataset,
                   tmp_path / "full")
    full.run()
    first = Trainer(make_job(registry, tiny_dataset, tmp_path / "a", **common), registry, tiny_dataset, tmp_path / "a")
    first.run(stop_at=4)
    ckpt = tmp_path / "a" / "checkpoints" / "step_0000004.pt"
    saved = read_checkpoint(ckpt)
    for key in ("policy_config", "spec", "stats", "model", "optimizer", "lr_schedule", "curriculum", "rng", "step"):
        assert key in saved
    resumed = Trainer(make_job(registry, tiny_dataset, tmp_path / "b", resume=str(ckpt), **common), registry,
                      tiny_dataset, tmp_path / "b")
    assert resumed.step == 4
    resumed.run()
    assert resumed.history == full.history  # bit-identical loss curve, including the first 4 from the checkpoint
    for (name, a), b in zip(full.module.state_dict().items(), resumed.module.state_dict().values()):
        assert torch.equal(a, b), name
    assert full.sigma(7) < full.sigma(0)


def test_curriculum_operator_never_acts_in_eval_mode(registry, tiny_dataset, tmp_path, make_job):
    needs_curriculum(registry)
    job = make_job(registry, tiny_dataset, tmp_path, steps=2, curriculum={
        "operator": {"type": "blur", "space": "pixel"}, "scheduler": {"type": "constant", "sigma0": 8.0}})
    trainer = Trainer(job, registry, tiny_dataset, tmp_path)
    model = trainer.module
    batch = torch.utils.data.default_collate([trainer.train_set[i] for i in range(4)])
    from factr_act.preprocess import prepare_inputs

    inputs = prepare_inputs(batch, trainer.spec, trainer.normalizer)
    model.eval()
    with torch.no_grad():
        blurred_eval = model(inputs, sigma=8.0).actions
        plain = model(inputs, sigma=0.0).actions
        assert torch.equal(blurred_eval, plain)  # eval mode: identity whatever sigma is
        model.train()
        model.config.__dict__  # noqa: B018 - dropout is 0 in the tiny config, so only the blur differs
        assert not torch.allclose(model(inputs, sigma=8.0).actions, plain, atol=1e-4)
    # a checkpoint never carries the operator: the deployed policy has none
    trainer.run()
    policy = ActPolicy.load(str(tmp_path / "final.pt"))
    assert policy.model._curriculum == (None, None) and not policy.model.training
    assert policy.method_label == "FACTR" and policy.metadata["step"] == 2


def test_inference_uses_the_training_preprocessing(registry, tiny_dataset, tmp_path, make_job):
    job = make_job(registry, tiny_dataset, tmp_path, steps=6, policy={"include_joint_state": True})
    trainer = Trainer(job, registry, tiny_dataset, tmp_path)
    final = trainer.run()
    policy = ActPolicy.load(str(final))
    ep = DatasetReader(tiny_dataset).episode(trainer.data_info["train_episodes"][0])
    obs = {k: v[5] for k, v in ep.items()}
    chunk = policy.predict_chunk(obs)
    item = trainer.train_set[5]  # frame 5 of the first training episode
    batch = torch.utils.data.default_collate([item])
    trainer.module.eval()
    with torch.no_grad():
        _, out = trainer.loss_on(batch, trainer.step, training=False)
    expected = trainer.normalizer.unnormalize("action", out.actions[0]).numpy()
    np.testing.assert_allclose(chunk, expected, rtol=1e-5, atol=1e-5)
    assert policy.last_attention["vision"] + policy.last_attention["force"] + policy.last_attention["state"] == \
        pytest.approx(1.0, abs=1e-5)


def test_force_policy_on_a_dataset_without_effort_fails_before_training(
    registry, tmp_path, make_job, write_dataset
):
    ds = write_dataset(tmp_path / "no_effort", episodes=2, frames=6, with_effort=False)
    with pytest.raises(ConfigError, match="observation.effort") as err:
        Trainer(make_job(registry, ds, tmp_path / "out"), registry, ds, tmp_path / "out")
    assert err.value.path == "train.policy.use_force"
    assert not (tmp_path / "out" / "checkpoints").exists()
    # the vision-only policy trains on it
    Trainer(make_job(registry, ds, tmp_path / "v", policy={"use_force": False}, val_fraction=0.0, steps=1),
            registry, ds, tmp_path / "v").run()


def test_empty_dataset_and_empty_split_are_clear_errors(registry, tmp_path, make_job, write_dataset):
    empty = tmp_path / "empty"
    DatasetWriter(empty, {"observation.images.front": {"dtype": "image", "shape": [32, 32, 3]},
                          "action": {"dtype": "float32", "shape": [3]}}, fps=10)
    with pytest.raises(FactrError, match="no episodes"):
        Trainer(make_job(registry, empty, tmp_path / "o"), registry, empty, tmp_path / "o")
    one = write_dataset(tmp_path / "one", episodes=1, frames=6)
    with pytest.raises(ConfigError, match="no validation episode"):
        Trainer(make_job(registry, one, tmp_path / "o2", val_fraction=0.2), registry, one, tmp_path / "o2")
    with pytest.raises(FactrError, match="dataset not found"):
        Trainer(make_job(registry, tmp_path / "nope", tmp_path / "o3"), registry, tmp_path / "nope", tmp_path / "o3")


def test_checkpoint_that_does_not_match_the_config_is_rejected(registry, tiny_dataset, tmp_path, make_job):
    final = Trainer(make_job(registry, tiny_dataset, tmp_path / "a", steps=2), registry, tiny_dataset,
                    tmp_path / "a").run()
    with pytest.raises(ConfigError, match="d_model") as err:
        Trainer(make_job(registry, tiny_dataset, tmp_path / "b", steps=4, resume=str(final),
                         policy={"d_model": 64}), registry, tiny_dataset, tmp_path / "b")
    assert err.value.path == "train.resume"
    # weights of another shape: one message naming the tensors, not a torch traceback
    from factr_act.config import ActPolicyConfig
    from factr_act.model.act_model import build_model
    from factr_act.preprocess import FeatureSpec

    ckpt = read_checkpoint(final)
    cfg = ActPolicyConfig.model_validate({**ckpt["policy_config"], "d_model": 64})
    with pytest.raises(FactrError, match="shape mismatches"):
        load_model_state(build_model(cfg, FeatureSpec.from_dict(ckpt["spec"])), ckpt["model"], "test")


def test_adaptive_scheduler_is_fed_the_measured_force_attention(registry, tiny_dataset, tmp_path, make_job):
    needs_curriculum(registry)
    curriculum = {"operator": {"type": "blur", "space": "latent", "axis": "tokens"},
                  "scheduler": {"type": "adaptive", "signal": "force_attention", "sigma0": 3.0,
                                "target_attention": 0.01, "smoothing": 0.0, "fast_decay_steps": 2}}
    trainer = Trainer(make_job(registry, tiny_dataset, tmp_path, steps=10, log_every=1, curriculum=curriculum),
                      registry, tiny_dataset, tmp_path)
    trainer.run(stop_at=3)
    # the force token holds well over 1% of the attention, so sigma fell at the fast rate, far below linear (2.1)
    assert trainer.sigma(3) == pytest.approx(0.0)
    assert trainer.scheduler.state_dict() == read_checkpoint(
        tmp_path / "checkpoints" / "step_0000003.pt")["curriculum"]


def test_features_the_dataset_lacks_name_the_config_field(registry, tmp_path, make_job, write_dataset):
    ds = write_dataset(tmp_path / "ds", episodes=2, frames=4)
    with pytest.raises(ConfigError, match=r"\['wrist'\] are not in the dataset; it has \['front'\]") as err:
        Trainer(make_job(registry, ds, tmp_path / "o", policy={"cameras": ["wrist"]}), registry, ds, tmp_path / "o")
    assert err.value.path == "train.policy.cameras"
    with pytest.raises(ConfigError, match="observation.gripper") as err:
        Trainer(make_job(registry, ds, tmp_path / "o", policy={"include_gripper_state": True}), registry, ds,
                tmp_path / "o")
    assert err.value.path == "train.policy.include_gripper_state"
