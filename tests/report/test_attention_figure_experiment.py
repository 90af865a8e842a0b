"""The attention figure of a real `factr experiment` report: a tiny pivot experiment (tests/eval/tiny_experiment.py:
2 one-second demonstrations, a 1-layer ACT trained 3 steps, episode 0 of each set traced) with the paper's four
rows: the scripted expert, ACT vision-only, ACT vision+force and FACTR (latent blur curriculum).

The traces are the evaluator's own, so this checks the figure against the format as written, not as assumed:
the ACT policy records alpha_V beside alpha_F, and with its default memory (vision tokens and the force token, no
proprio token) the two sum to 1. The policies are barely trained; the test checks which episode and methods the
figure shows and that the contact shading follows tau_ext, never what the attention values are. (These 0.6 s
episodes end before the arm reaches the block, so here the shading is checked to be empty where tau_ext shows no
contact; test_attention_figure.py checks shaded contact phases on hand-made traces.)
"""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("factr_mujoco")
pytest.importorskip("factr_act")

import factr_api.experiment as runner  # noqa: E402
from factr_api.report import EvalResults  # noqa: E402
from factr_api.report.attention_figure import CONTACT_GID, FIGURE_NAME, compare, draw  # noqa: E402
from tests.eval.tiny_experiment import tiny_base  # noqa: E402

pytestmark = pytest.mark.slow  # records, trains and evaluates four methods (about a minute)

EXPERIMENT = """
title: tiny attention figure check
expert: true
""" + tiny_base(plot_episode=0) + """
methods:
  - label: Vision only
    set: {train.policy.use_force: false}
  - label: Vision and force
  - label: FACTR
    set:
      train.curriculum:
        operator: {type: blur, space: latent}
        scheduler: {type: linear, sigma0: 5.0, warmup_steps: 1}
"""


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    root = tmp_path_factory.mktemp("attention")
    (root / "attention.yaml").write_text(EXPERIMENT)
    assert runner.main([str(root / "attention.yaml"), "--out", str(root / "out"), "--workers", "1"]) == 0
    saved = json.loads((root / "out" / "experiment.json").read_text())
    paths = [root / "out" / p for p in saved["results"]["main"]]  # an absolute p stays itself
    return root / "out" / "report_attention", [EvalResults.load(p) for p in paths], paths


def test_the_experiment_report_shows_the_force_methods_on_the_same_test_episode(experiment):
    report, results, paths = experiment
    assert [r.label for r in results] == ["Scripted expert", "Vision only", "Vision and force", "FACTR"]
    comparison, with_force, left_out = compare(results, paths)
    assert with_force == ["Vision and force", "FACTR"]
    assert left_out == ["Scripted expert", "Vision only"]
    test_object = next(o.name for o in results[0].objects if o.set == "test")
    assert comparison.key == ("test", test_object, 0)
    text = (report / "report.md").read_text()
    assert (report / FIGURE_NAME).stat().st_size > 5000
    section = text.split("## Attention to force")[1].split("\n## ")[0]
    assert f"]({FIGURE_NAME})" in section and f"{test_object} (test), episode 0" in section
    for panel, result in zip(comparison.panels, results[2:]):
        episode = next(e for o in result.objects if o.name == test_object for e in o.episodes if e.index == 0)
        assert panel.outcome.startswith("success" if episode.success else "failure")
        assert not panel.vision_derived  # the evaluator records alpha_V itself
        np.testing.assert_allclose(panel.alpha_force + panel.alpha_vision, 1.0, atol=1e-5)


def test_the_shading_follows_the_evaluators_tau_ext(experiment):
    _, results, paths = experiment
    comparison, _, _ = compare(results, paths)
    _, test_object, _ = comparison.key
    fig = draw(comparison)
    for ax, path in zip(fig.axes, paths[2:]):
        with np.load(path.parent / "traces" / f"{test_object}_ep0.npz") as data:
            t, norm = data["t"], np.linalg.norm(data["tau_ext"], axis=1)
        contact = norm > np.median(norm[:5]) + 5.0  # the documented rule, recomputed here
        spans = [(p.get_x(), p.get_x() + p.get_width()) for p in ax.patches if p.get_gid() == CONTACT_GID]
        shaded = np.array([any(a <= x < b - 1e-9 for a, b in spans) for x in t])
        np.testing.assert_array_equal(shaded, contact)
