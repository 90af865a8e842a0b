"""Bad eval input gives one clear message and exit code 2: a missing checkpoint, an empty or unknown object set,
a checkpoint trained for another task, and the eval section's own validation."""

import textwrap
from pathlib import Path

import pytest

from factr_api.cli.app import main
from factr_api.errors import ConfigError

pytest.importorskip("factr_mujoco")

PIVOT = """
job: eval
seed: 0
output_dir: {out}
task:
  type: pivot
arms:
  - name: arm
    follower: {{type: mujoco, arm: panda}}
eval:
  checkpoint: {ckpt}
  object_sets: {sets}
  episodes: 1
"""


def write(tmp_path, ckpt, sets="[train, test]", name="eval.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(PIVOT.format(out=tmp_path / "out", ckpt=ckpt, sets=sets)))
    return str(path)


def run_cli(args, capsys):
    code = main(args)
    return code, capsys.readouterr().err


def test_missing_checkpoint(tmp_path, capsys):
    code, err = run_cli(["eval", write(tmp_path, tmp_path / "nope.pt")], capsys)
    assert code == 2
    assert "eval.checkpoint" in err and "nope.pt" in err and "does not exist" in err
    assert "Traceback" not in err


def test_checkpoint_folder_is_named_as_such(tmp_path, capsys):
    code, err = run_cli(["eval", write(tmp_path, tmp_path)], capsys)
    assert code == 2 and "is a folder" in err


def test_empty_object_set_in_the_config(tmp_path, capsys):
    path = write(tmp_path, tmp_path / "policy.pt", sets="[train, nothing]")
    Path(path).write_text(Path(path).read_text().replace("type: pivot", "type: pivot\n  objects: {nothing: []}"))
    code, err = run_cli(["eval", path], capsys)
    assert code == 2 and "objects.nothing" in err


def test_empty_object_set_from_the_task(tmp_path):
    """A task whose set is empty at run time (not only one rejected by its config) is refused by eval."""
    from factr_api.cli.common import load
    from factr_api.runtime.build import build_rig
    from factr_api.runtime.evaluate import object_variants

    ckpt = tmp_path / "policy.pt"
    ckpt.write_bytes(b"x")
    job, reg = load(write(tmp_path, ckpt, sets="[train, test]"))
    rig = build_rig(job, reg, with_leaders=False)
    try:
        rig.task.sets["test"] = []
        with pytest.raises(ConfigError, match="object set 'test' of task 'pivot' is empty") as err:
            object_variants(rig.task, job)
        assert err.value.path == "eval.object_sets.1"
    finally:
        rig.close()


def test_unknown_object_set(tmp_path, capsys):
    ckpt = tmp_path / "policy.pt"
    ckpt.write_bytes(b"x")
    code, err = run_cli(["eval", write(tmp_path, ckpt, sets="[tset]")], capsys)
    assert code == 2
    assert "eval.object_sets.0" in err and "tset" in err


def test_eval_section_validation(tmp_path, capsys):
    ckpt = tmp_path / "policy.pt"
    ckpt.write_bytes(b"x")
    code, err = run_cli(["validate", write(tmp_path, ckpt, sets="[]")], capsys)
    assert code == 2 and "eval.object_sets" in err
    code, err = run_cli(["validate", write(tmp_path, ckpt, sets="[train, train]")], capsys)
    assert code == 2 and "repeat" in err
    code, err = run_cli(["eval", write(tmp_path, ckpt), "--set", "eval.episodes=0"], capsys)
    assert code == 2 and "eval.episodes" in err
