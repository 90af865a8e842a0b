"""A rerun's report gives each reused stage the time it took when it ran, marked as reused, not the 0.0 s of the
reuse check (docs/experiments.md "Reuse"): the tiny experiment (expert row, a plain method, a method with two
candidates chosen on val) runs once in two worker processes, then again in this process, reusing everything.

- each stage stores its wall and CPU time with its result (DONE.json of a training, an evaluation, the expert;
  record_time.json for the recording), and the first report shows those numbers;
- the rerun reuses every stage and reports the first run's numbers, each marked `(reused)`, with a line saying
  what reused means; experiment.json keeps numbers in `timings`/`cpu_s` and lists the stages in `reused`;
- a result from a run made before stages stored their times says "reused, time not recorded" (null in
  experiment.json), never 0.0;
- the total is the rerun's own time.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("factr_mujoco")
pytest.importorskip("factr_act")

import factr_api.experiment as runner  # noqa: E402
from factr_api.experiment_report import REUSED_NOTE  # noqa: E402
from tests.eval.tiny_experiment import tiny_base  # noqa: E402

FILE = """
title: tiny reuse times
expert: true
""" + tiny_base() + """
methods:
  - label: Vision and force
  - label: NoiseAug
    candidates:
      - {name: mild, set: {train.policy.noise_aug: {probability: 0.2, level: 0.05}}}
      - {name: strong, set: {train.policy.noise_aug: {probability: 0.8, level: 0.3}}}
    select: {set: {eval.episodes: 1}}
"""
STAGES = ["record_s", "eval_s/Scripted expert/main", "train_s/Vision and force", "eval_s/Vision and force/main",
          "train_s/NoiseAug [mild]", "select_s/NoiseAug [mild]", "train_s/NoiseAug [strong]",
          "select_s/NoiseAug [strong]", "eval_s/NoiseAug/main"]  # the serial order: the report's


def _stage_files(out: Path) -> dict:
    """Where each stage stored its times."""
    return {"record_s": out / "record_time.json",
            "eval_s/Scripted expert/main": out / "scripted_expert" / "main" / "DONE.json",
            "train_s/NoiseAug [mild]": out / "noiseaug" / "candidates" / "mild" / "train" / "DONE.json",
            "select_s/NoiseAug [mild]": out / "noiseaug" / "candidates" / "mild" / "val" / "DONE.json",
            "train_s/NoiseAug [strong]": out / "noiseaug" / "candidates" / "strong" / "train" / "DONE.json",
            "select_s/NoiseAug [strong]": out / "noiseaug" / "candidates" / "strong" / "val" / "DONE.json",
            "eval_s/NoiseAug/main": out / "noiseaug" / "main" / "DONE.json",
            "train_s/Vision and force": out / "vision_and_force" / "train" / "DONE.json",
            "eval_s/Vision and force/main": out / "vision_and_force" / "main" / "DONE.json"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("reuse_times")
    path, out = root / "times.yaml", root / "out"
    path.write_text(FILE)
    assert runner.main([str(path), "--out", str(out), "--workers", "2"]) == 0
    first = json.loads((out / "experiment.json").read_text())
    first_report = (out / "report_times" / "report.md").read_text()
    # as if made before stages stored their times: the stamp of this evaluation has its fingerprint only
    old = out / "vision_and_force" / "main" / "DONE.json"
    old.write_text(json.dumps({"fingerprint": json.loads(old.read_text())["fingerprint"]}))
    assert runner.main([str(path), "--out", str(out), "--workers", "1"]) == 0
    second = json.loads((out / "experiment.json").read_text())
    return {"out": out, "first": first, "first_report": first_report, "second": second,
            "second_report": (out / "report_times" / "report.md").read_text()}


def test_each_stage_stores_its_time_with_its_result_and_reports_it(runs):
    first = runs["first"]
    assert [k for k in first["timings"] if not k.startswith("total_wall_s")] == STAGES
    assert first["reused"] == []
    for name, stamp in _stage_files(runs["out"]).items():
        if name == "eval_s/Vision and force/main":
            continue  # rewritten as an old run's stamp
        stored = json.loads(stamp.read_text())
        assert (round(stored["wall_s"], 1), round(stored["cpu_s"], 1)) == \
            (first["timings"][name], first["cpu_s"][name]), name
        assert stored["wall_s"] > 0 and stored["cpu_s"] > 0, (name, stored)  # each ran a real job here
    assert "(reused)" not in runs["first_report"] and REUSED_NOTE not in runs["first_report"]


def test_a_rerun_reports_the_first_runs_times_marked_reused(runs):
    first, second, report = runs["first"], runs["second"], runs["second_report"]
    assert second["reused"] == STAGES  # everything was reused, in the report's order
    for name in STAGES:
        if name == "eval_s/Vision and force/main":
            continue
        assert (second["timings"][name], second["cpu_s"][name]) == (first["timings"][name], first["cpu_s"][name])
        assert f"| {name} | {first['timings'][name]} (reused) | {first['cpu_s'][name]} |" in report, name
    assert REUSED_NOTE in report
    lines = report.splitlines()
    assert lines[lines.index(REUSED_NOTE) - 2].startswith("| total_wall_s (1 worker) |")  # just under the table


def test_a_stage_from_a_run_that_stored_no_time_says_so(runs):
    second, report = runs["second"], runs["second_report"]
    name = "eval_s/Vision and force/main"
    assert f"| {name} | reused, time not recorded | |" in report
    assert second["timings"][name] is None and second["cpu_s"][name] is None  # unknown, not 0.0
    assert name in second["reused"]


def test_the_total_is_the_reruns_own_time(runs):
    first, second = runs["first"], runs["second"]
    (total,) = [k for k in second["timings"] if k.startswith("total_wall_s")]
    assert total == "total_wall_s (1 worker)"
    assert isinstance(second["timings"][total], float) and isinstance(second["cpu_s"][total], float)
    assert total not in second["reused"]
    # the rerun trained and evaluated nothing: its own CPU time is less than the stages' stored CPU times
    stored_cpu = sum(v for k, v in first["cpu_s"].items() if not k.startswith("total_wall_s"))
    assert second["cpu_s"][total] < stored_cpu


def test_a_recording_continued_later_stores_both_parts_time(tmp_path):
    """A dataset short of episodes records only the missing ones; the stored time is then the two parts' sum
    (the whole dataset's), and a dataset this experiment did not record has no stored time at all."""
    path, out = tmp_path / "times.yaml", tmp_path / "out"
    path.write_text(FILE)
    stamp = out / "record_time.json"
    assert runner.main([str(path), "--out", str(out), "--record-only", "--set", "base.record.episodes=1"]) == 0
    one = json.loads(stamp.read_text())
    assert one["episodes"] == 1 and one["dataset"] == str(out / "data") and one["wall_s"] > 0
    assert runner.main([str(path), "--out", str(out), "--record-only"]) == 0  # the file's 2 episodes: 1 more
    two = json.loads(stamp.read_text())
    assert two["episodes"] == 2 and two["wall_s"] > one["wall_s"] and two["cpu_s"] > one["cpu_s"]
    # another experiment folder using that dataset (--dataset) did not record it: nothing stored there
    other = tmp_path / "other"
    assert runner.main([str(path), "--out", str(other), "--dataset", str(out / "data"), "--record-only"]) == 0
    assert not (other / "record_time.json").exists()
