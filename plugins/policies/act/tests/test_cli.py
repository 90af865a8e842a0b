"""`factr train CONFIG` and the train stage of `factr compose`: checkpoint written, bad input exits 2."""

import yaml

from factr_api.cli.app import main


def write_config(path, dataset, output, **policy):
    cfg = {"job": "train", "seed": 1, "output_dir": str(output),
           "train": {"policy": {"type": "act", "preset": "cpu", "vision": {"type": "vit", "depth": 1,
                                                                           "image_size": 32},
                                "d_model": 32, "n_heads": 2, "enc_layers": 1, "dec_layers": 1, "ff_dim": 32,
                                "chunk_size": 4, "force_hidden": 16, **policy},
                     "dataset": str(dataset), "steps": 3, "batch_size": 4, "warmup_steps": 1,
                     "val_fraction": 0.25, "log_every": 1, "val_every": 2}}
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_factr_train_writes_a_loadable_checkpoint_and_tensorboard_logs(tiny_dataset, tmp_path):
    cfg = write_config(tmp_path / "job.yaml", tiny_dataset, tmp_path / "run")
    assert main(["train", str(cfg), "--set", "train.steps=2"]) == 0
    final = tmp_path / "run" / "train" / "final.pt"
    from factr_act.checkpoint import read_checkpoint
    from factr_act.policy import ActPolicy

    ckpt = read_checkpoint(final)
    assert ckpt["step"] == 2 and ckpt["train_config"]["steps"] == 2
    assert ActPolicy.load(str(final)).config.chunk_size == 4
    assert list((tmp_path / "run" / "train" / "tb").glob("events.out.tfevents.*"))


def test_train_stage_takes_the_dataset_a_record_stage_wrote(tiny_dataset, tmp_path):
    from rich.console import Console

    from factr_api.config import validate_job
    from factr_api.plugins import make_plugin_manager
    from factr_api.runtime import train as stage

    reg = make_plugin_manager().registry
    data = yaml.safe_load(write_config(tmp_path / "j.yaml", tiny_dataset, tmp_path / "run").read_text())
    data["train"].pop("dataset")
    data["record"] = {"root": str(tmp_path / "not_recorded_yet")}
    data["train"]["tensorboard"] = False
    job = validate_job(data, reg)
    state = {"dataset": str(tiny_dataset)}
    stage.run(job, reg, Console(file=open(tmp_path / "log.txt", "w")), state)
    assert state["checkpoint"].endswith("final.pt")


def test_force_policy_without_effort_exits_2_with_the_yaml_path(tmp_path, capsys, write_dataset):
    ds = write_dataset(tmp_path / "noeff", episodes=2, frames=5, with_effort=False)
    cfg = write_config(tmp_path / "job.yaml", ds, tmp_path / "run")
    assert main(["train", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "train.policy.use_force" in err and "observation.effort" in err and "Traceback" not in err
    assert not (tmp_path / "run" / "train" / "checkpoints").exists()
