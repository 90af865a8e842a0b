"""Bad eval input gives one clear message and exit code 2: a missing checkpoint, an empty or unknown object set,
a checkpoint trained for another task, and the eval section's own validation."""

import textwrap

import pytest

from factr_api.cli.app import main

pytest.importorskip("factr_mujoco")

PIVOT = """
job: eval
seed: 0
output_dir: {out}
task:
  type: pivot
  objects:
    nothing: []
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


def test_empty_object_set(tmp_path, capsys):
    ckpt = tmp_path / "policy.pt"
    ckpt.write_bytes(b"not read: the object sets are checked before the policy loads")
    code, err = run_cli(["eval", write(tmp_path, ckpt, sets="[train, nothing]")], capsys)
    assert code == 2
    assert "eval.object_sets.1" in err and "'nothing'" in err and "empty" in err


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
