"""The attention section of a real two-seed `factr experiment` report (tests/eval/tiny_experiment.py: pivot, a
1-layer ACT trained 3 steps, episode 0 of each set traced; docs/experiments.md: ``seeds: [3, 4]`` runs the
protocol per seed under ``<out>/seed_<s>/`` and pools the results per method and set).

The traces are the evaluator's own, stored relative to each seed's results.json. The table must pool both seeds'
traced episodes (2 seeds x 1 traced episode per set) with the numbers recomputed here from the trace files (the
documented contact rule: torque norm above the median of its first 5 steps by 5 N·m); the figure is the first
seed's episode and says so; the one-seed run of the same file keeps the one-seed wording and numbers, as
`factr report` writes them from its results files. The policies are barely trained: nothing here depends on
what the attention values are.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("factr_mujoco")
pytest.importorskip("factr_act")

import factr_api.experiment as runner  # noqa: E402
from factr_api.report import EvalResults, write_report  # noqa: E402
from factr_api.report.attention_figure import FIGURE_NAME  # noqa: E402
from tests.eval.tiny_experiment import tiny_base  # noqa: E402
from tests.report.expected_attention import expected_cell  # noqa: E402

pytestmark = pytest.mark.slow  # records, trains and evaluates two methods for three seeds' runs (under a minute)

SINGLE = """
title: tiny attention seeds check
""" + tiny_base(plot_episode=0) + """
methods:
  - label: Vision and force
  - label: FACTR
    set:
      train.curriculum:
        operator: {type: blur, space: latent}
        scheduler: {type: linear, sigma0: 5.0, warmup_steps: 1}
"""
MULTI = SINGLE.replace("title: tiny attention seeds check", "title: tiny attention seeds check\nseeds: [3, 4]")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("attention_seeds")
    (root / "single.yaml").write_text(SINGLE)
    (root / "multi.yaml").write_text(MULTI)
    assert runner.main([str(root / "single.yaml"), "--out", str(root / "single"), "--workers", "1"]) == 0
    assert runner.main([str(root / "multi.yaml"), "--out", str(root / "multi"), "--workers", "2"]) == 0
    return root


def _load(paths) -> list:
    return [(EvalResults.load(p), Path(p)) for p in paths]


def _section(text: str) -> str:
    return text.split("## Attention to force")[1].split("\n## ")[0]


def test_the_two_seed_report_pools_both_seeds_traces_and_draws_seed_3s_episode(runs):
    saved = json.loads((runs / "multi" / "experiment.json").read_text())
    per_seed = {seed: _load(paths) for seed, paths in saved["results"]["main"].items()}
    assert sorted(per_seed) == ["3", "4"]
    section = _section((runs / "multi" / "report_multi" / "report.md").read_text())
    assert "over the traced episodes of every seed (seeds 3, 4, pooled" in section
    for i, label in enumerate(["Vision and force", "FACTR"]):
        sources = [per_seed["3"][i], per_seed["4"][i]]
        # each seed traced its own episodes, each beside its own results file
        assert all((p.parent / e.trace).is_file() for r, p in sources for o in r.objects for e in o.episodes
                   if e.trace)
        cells = [expected_cell(sources, s) for s in ("train", "test")]
        assert all(c.endswith("(2 ep.)") for c in cells), cells  # 2 seeds x episode 0 of the set's one object
        assert f"| {label} | {cells[0]} | {cells[1]} |" in section, section
    test_object = next(o.name for o in per_seed["3"][0][0].objects if o.set == "test")
    assert f"{test_object} (test), episode 0 of seed 3" in section and "of seed 4" not in section
    assert f"]({FIGURE_NAME})" in section
    assert (runs / "multi" / "report_multi" / FIGURE_NAME).stat().st_size > 5000


def test_the_one_seed_run_keeps_the_one_seed_attention_section(runs):
    saved = json.loads((runs / "single" / "experiment.json").read_text())
    rows = _load(saved["results"]["main"])
    text = (runs / "single" / "report_single" / "report.md").read_text()
    section = _section(text)
    assert "over the traced episodes, before/without contact" in section and "seed" not in section
    for label, source in zip(["Vision and force", "FACTR"], rows):
        cells = [expected_cell([source], s) for s in ("train", "test")]
        assert all(c.endswith("(1 ep.)") for c in cells), cells
        assert f"| {label} | {cells[0]} | {cells[1]} |" in section
    # the section `factr report` writes from the same results files
    plain = write_report([r for r, _ in rows], runs / "plain", results_paths=[p for _, p in rows])
    assert _section(plain.read_text()) == section
