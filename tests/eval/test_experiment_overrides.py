"""`factr experiment --set methods[LABEL].KEY=VALUE` (factr_api/experiment_overrides.py, docs/experiments.md
"Changing a run from the command line"): a method's own settings can be changed for one run, without a copy of
the file.

What is checked, as docs/experiments.md states it:
- the order of the layers, each over the ones before: the file's base < the preset's base < --set base.* < the
  method's set < the method's preset < a candidate's set < --set methods[LABEL].* (seven keys, key j set by the
  first j layers, each layer writing its own number: the composed job holds layer j's number for key j);
- an override changes that method's config fingerprints (every candidate's) and no other method's; a run
  without one composes exactly the jobs a run had before the option existed (so finished stages are reused);
- an unknown label or a malformed key is one message naming what is wrong and the valid labels, exit 2.
Nothing is recorded or trained: jobs are composed and validated only.
"""

from __future__ import annotations

import copy

import pytest

pytest.importorskip("factr_mujoco")
pytest.importorskip("factr_act")

import factr_api.experiment as runner  # noqa: E402
from factr_api.cli.common import registry  # noqa: E402
from factr_api.experiment_stages import _fingerprint  # noqa: E402
from tests.eval.tiny_experiment import tiny_base  # noqa: E402

# key j (1-based) is set by layers 1..j; layer L writes 10 * L + j, so the winner of key j must be layer j
KEYS = ["train.log_every", "train.steps", "train.batch_size", "train.checkpoint_every", "train.warmup_steps",
        "train.policy.chunk_size", "eval.episodes"]
LAYERS = ["file base", "preset base", "--set base", "method set", "method preset", "candidate set",
          "--set methods"]


def value(layer: int, key: int) -> int:
    return 10 * layer + key


def layer_set(layer: int) -> dict:
    """{dotted.key: value} that layer `layer` (1-based) writes: every key j >= layer."""
    return {KEYS[j - 1]: value(layer, j) for j in range(layer, len(KEYS) + 1)}


def flow(mapping: dict) -> str:
    return "{" + ", ".join(f"{k}: {v}" for k, v in mapping.items()) + "}"


def experiment_file(tmp_path) -> str:
    import yaml

    text = tiny_base() + f"""
methods:
  - label: Chosen method
    set: {flow(layer_set(4))}
    presets: {{cpu: {flow(layer_set(5))}}}
    candidates:
      - {{name: only, set: {flow(layer_set(6))}}}
  - label: FACTR
    set: {flow(layer_set(4))}
    presets: {{cpu: {flow(layer_set(5))}}}
  - label: Other
presets:
  cpu: {flow(layer_set(2))}
"""
    data = yaml.safe_load(text)
    for j in range(1, len(KEYS) + 1):  # layer 1: the file's base itself
        section, *rest = KEYS[j - 1].split(".")
        node = data["base"][section]
        for part in rest[:-1]:
            node = node[part]
        node[rest[-1]] = value(1, j)
    path = tmp_path / "layers.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return str(path)


_REGISTRY = []


def build(path: str, preset: str | None, extra: list[str]) -> runner.Experiment:
    exp = runner.Experiment(path, preset, extra, None)
    if not _REGISTRY:  # the installed plugins, found once
        _REGISTRY.append(registry())
    exp.registry = _REGISTRY[0]
    return exp


def read(job, dotted: str):
    node = job
    for part in dotted.split("."):
        node = getattr(node, part)
    return node


def cli_sets(layer: int, label: str) -> list[str]:
    if layer == 3:
        return [f"base.{k}={v}" for k, v in layer_set(3).items()]
    return [f"methods[{label}].{k}={v}" for k, v in layer_set(7).items()]


def test_each_layer_is_over_the_ones_before_it(tmp_path):
    path = experiment_file(tmp_path)
    exp = build(path, "cpu", cli_sets(3, "") + cli_sets(7, "Chosen method"))
    method = exp.method("Chosen method")
    job = exp.train_job(method, method.candidates[0])
    got = {KEYS[j - 1]: read(job, KEYS[j - 1]) for j in range(1, len(KEYS) + 1)}
    assert got == {KEYS[j - 1]: value(j, j) for j in range(1, len(KEYS) + 1)}, \
        "key j must hold the value of layer j: " + ", ".join(f"{KEYS[j - 1]} <- {LAYERS[j - 1]}"
                                                           for j in range(1, len(KEYS) + 1))
    # a method without candidates: the command line's override is over its preset and its set
    over = ["methods[FACTR].train.warmup_steps=75", "methods[FACTR].train.steps=72", "methods[FACTR].eval.episodes=77"]
    factr = build(path, "cpu", over)
    job = factr.train_job(factr.method("FACTR"))
    assert (read(job, "train.warmup_steps"), read(job, "train.steps")) == (75, 72)
    assert read(job, "train.policy.chunk_size") == value(5, 6)  # not overridden: the method's preset, as in the file
    # the evaluation jobs of the method get it too
    e = factr.evals[0]
    assert factr.job("eval", factr.method("FACTR"), e, **{"eval.checkpoint": path}).eval.episodes == 77
    # without the preset the method's presets are not applied; the override still is
    plain = build(path, None, over)
    job = plain.train_job(plain.method("FACTR"))
    assert (read(job, "train.log_every"), read(job, "train.policy.chunk_size"), read(job, "train.steps")) == \
        (value(1, 1), value(4, 6), 72)


def fingerprints(exp) -> dict:
    out = {}
    for m in exp.methods:
        for c in m.candidates or [None]:
            name = m.label + (f" [{c.name}]" if c else "")
            out[f"train {name}"] = _fingerprint(exp.train_job(m, c), "train")
            for e in exp.evals:
                out[f"eval {name}"] = _fingerprint(
                    exp.job("eval", m, e, candidate=c, **{"eval.checkpoint": exp.path}), "eval")
    return out


def test_an_override_changes_that_methods_fingerprints_and_no_others(tmp_path):
    path = experiment_file(tmp_path)
    before = fingerprints(build(path, "cpu", ["base.seed=4"]))
    after = fingerprints(build(path, "cpu", ["base.seed=4", "methods[Chosen method].train.steps=5"]))
    changed = {k for k in before if before[k] != after[k]}
    assert changed == {"train Chosen method [only]", "eval Chosen method [only]"}
    other = fingerprints(build(path, "cpu", ["base.seed=4", "methods[Other].eval.episodes=1"]))
    assert {k for k in before if before[k] != other[k]} == {"eval Other"}  # eval only: train drops eval


def test_without_the_option_the_jobs_are_composed_as_before(tmp_path):
    """The composition rule the runner had before `methods[...]` existed, written out here: deep copy of base,
    the preset's overrides, --set base.*, then the method's set and preset, then the candidate's set."""
    from factr_api.config import apply_overrides, validate_job
    from factr_api.experiment import _overrides

    path = experiment_file(tmp_path)
    extra = ["base.seed=5", "base.eval.episodes=1"]
    exp = build(path, "cpu", extra)
    for m in exp.methods:
        for c in m.candidates or [None]:
            base = apply_overrides(copy.deepcopy(exp.config.base), _overrides(exp.config.presets["cpu"]))
            data = apply_overrides({"base": base}, extra)["base"]
            data = apply_overrides(data, _overrides(m.set))
            data = apply_overrides(data, _overrides(m.presets.get("cpu")))
            if c is not None:
                data = apply_overrides(data, _overrides(c.set))
            data = apply_overrides(data, [f"train.dataset={exp.dataset_root()}", "train.output=x"])
            data.update(job="train", output_dir=str(exp.out))
            expected = validate_job(data, exp.registry)
            assert _fingerprint(exp.train_job(m, c), "train") == _fingerprint(expected, "train")


@pytest.mark.parametrize("item, says", [
    ("methods[Nope].train.steps=5", "no method labelled 'Nope' in this file; its methods are "
                                    "['Chosen method', 'FACTR', 'Other']"),
    ("methods[factr].train.steps=5", "no method labelled 'factr'"),  # labels are written exactly
    ("methods[FACTR]=5", "after methods[FACTR] comes .KEY=VALUE"),
    ("methods[FACTR]train.steps=5", "after methods[FACTR] comes .KEY=VALUE"),
    ("methods[FACTR].=5", "after methods[FACTR] comes .KEY=VALUE"),
    ("methods[FACTR].train.steps", "after methods[FACTR] comes .KEY=VALUE"),
    ("train.steps=5", "an experiment's overrides are base.KEY=VALUE or methods[LABEL].KEY=VALUE"),
    ("methods[Chosen method].candidates[only].train.steps=5", "applies to every candidate of Chosen method"),
])
def test_a_bad_method_override_is_one_message_and_exit_2(tmp_path, capsys, item, says):
    path = experiment_file(tmp_path)
    assert runner.main([path, "--preset", "cpu", "--validate", "--set", item]) == 2
    err = " ".join(capsys.readouterr().err.split())  # the console wraps long lines
    assert says in err and "Traceback" not in err, err
    assert f"'{item}'" in err  # the message quotes what was given


def test_the_command_line_reaches_a_methods_setting_the_file_gives_it(tmp_path, capsys):
    """The case that needed a copy of the file: a shorter training than a method's own curriculum warm-up."""
    path = tmp_path / "warm.yaml"
    path.write_text(tiny_base() + """
methods:
  - label: FACTR
    set: {train.curriculum: {operator: {type: blur, space: latent},
                             scheduler: {type: linear, sigma0: 5.0, warmup_steps: 100}}}
""")
    assert runner.main([str(path), "--validate", "--set", "base.train.steps=50"]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "methods[FACTR].train.curriculum.scheduler.warmup_steps: warm-up of 100 steps" in err
    assert runner.main([str(path), "--validate", "--set", "base.train.steps=50",
                        "--set", "methods[FACTR].train.curriculum.scheduler.warmup_steps=10"]) == 0


def test_a_method_preset_that_a_candidate_replaces_is_refused(tmp_path, capsys):
    """The layers put a candidate's set after the method's preset; a candidate that sets the whole block above a
    preset key (`train.curriculum: {...}` over `train.curriculum.scheduler.warmup_steps`) silently discards the
    preset's value. That happened to examples/experiment_pivot_regime.yaml (session 6): refused, exit 2; dotted
    candidate keys below the block keep the preset's value and validate."""
    block = tmp_path / "block.yaml"
    block.write_text(tiny_base() + """
methods:
  - label: FACTR
    presets: {cpu: {train.curriculum.scheduler.warmup_steps: 1}}
    candidates:
      - {name: s5, set: {train.curriculum: {operator: {type: blur, space: latent},
                                            scheduler: {type: linear, sigma0: 5.0, warmup_steps: 2}}}}
presets: {cpu: {train.log_every: 7}}
""")
    assert runner.main([str(block), "--preset", "cpu", "--validate"]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert ("methods[FACTR].presets.cpu.train.curriculum.scheduler.warmup_steps: never applies: candidate 's5' "
            "sets the whole 'train.curriculum' block") in err and "Traceback" not in err, err
    assert runner.main([str(block), "--validate"]) == 0  # without the preset nothing is lost
    dotted = tmp_path / "dotted.yaml"
    dotted.write_text(tiny_base() + """
methods:
  - label: FACTR
    set: {train.curriculum: {operator: {type: blur, space: latent},
                             scheduler: {type: linear, sigma0: 5.0, warmup_steps: 100}}}
    presets: {cpu: {train.curriculum.scheduler.warmup_steps: 1}}
    candidates:
      - {name: s2, set: {train.curriculum.scheduler.sigma0: 2.0}}
presets: {cpu: {train.log_every: 7}}
""")
    exp = build(str(dotted), "cpu", [])
    method = exp.method("FACTR")
    scheduler = exp.train_job(method, method.candidates[0]).train.curriculum.scheduler
    assert (scheduler.sigma0, scheduler.warmup_steps) == (2.0, 1)  # the candidate's sigma0, the preset's warm-up
