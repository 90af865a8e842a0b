"""The paper's attention figure in every report (`attention_compare.png`), from trace files in the evaluator's
on-disk format (`factr_api.runtime.evaluate`: ``traces/<object>_ep<e>.npz`` next to ``results.json``, written
with `np.savez_compressed`, keys t, tau_ext, q, target, attention_force, attention_vision, arms, success_t,
perturb_t).

What the paper's figure shows (§ "Policies with FACTR learn to identify mode switching", Fig. test_analysis): for
a rollout on a novel object, the first decoder layer's mean cross-attention of the action tokens on the force
token (blue) and the vision tokens (orange) over time, side by side for the methods, contact marked. The contact
rule is the report's (docs: torque norm above its episode-start level by 5 N·m); the tests recompute it here from
tau_ext, not through the module under test.
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_rgba

from factr_api.report import EpisodeResult, EvalResults, ObjectResult, write_report
from factr_api.report.attention_figure import CONTACT_GID, FIGURE_NAME, compare, draw

OBJECTS = [("train", "BoxA"), ("test", "BoxB"), ("test", "BoxC")]
EPISODES = 2
T = 40
DT = 0.1
REST = 0.3  # N·m per joint at rest (sensor bias): norm 0.79 over 7 joints
PRESS = 4.0  # N·m per joint in contact: norm 10.6, 9.8 above the rest level


def contact_phases(offset: int) -> np.ndarray:
    """Two contact phases, the second lasting to the episode's end (shifted by `offset` per episode)."""
    steps = np.zeros(T, dtype=bool)
    steps[10 + offset:18 + offset] = True
    steps[30 + offset:] = True
    return steps


def make_trace(contact: np.ndarray, force_free: float, force_contact: float, *, vision: str = "recorded",
               success_t: float = np.nan) -> dict:
    """A trace as `run_episode` stores it. The memory holds a proprio token too (0.1 of the attention), so the
    recorded alpha_V is not 1 - alpha_F: a figure that derived it would draw other values."""
    t = DT * np.arange(T)
    tau = np.where(contact[:, None], PRESS, REST) * np.ones((T, 7))
    force = np.where(contact, force_contact, force_free) + 0.001 * np.arange(T)
    trace = {"t": t, "tau_ext": tau, "q": np.zeros((T, 7)), "target": np.zeros((T, 7)), "attention_force": force,
             "arms": np.asarray(1), "success_t": np.asarray(success_t), "perturb_t": np.asarray(np.nan)}
    if vision == "recorded":
        trace["attention_vision"] = 0.9 - force
    elif vision == "nan":  # a policy without attention: the rollout writes NaN for both
        trace["attention_force"] = np.full(T, np.nan)
        trace["attention_vision"] = np.full(T, np.nan)
    return trace  # vision == "absent": a trace from a policy that reports alpha_F only


def write_method(root, label: str, traced: dict, successes: set = frozenset()):
    """`root/<label>/results.json` and its traces; `traced[(set, object, episode)] = trace`."""
    folder = root / label.replace(" ", "_").replace("(", "").replace(")", "").replace("+", "_")
    objects = []
    for s, name in OBJECTS:
        episodes = []
        for e in range(EPISODES):
            rel = None
            if (s, name, e) in traced:
                rel = f"traces/{name}_ep{e}.npz"
                (folder / "traces").mkdir(parents=True, exist_ok=True)
                np.savez_compressed(folder / rel, **traced[(s, name, e)])
            episodes.append(EpisodeResult(index=e, seed=100 * len(objects) + e, success=(s, name, e) in successes,
                                          duration_s=T * DT, trace=rel))
        objects.append(ObjectResult(name=name, set=s, episodes=episodes))
    result = EvalResults(task="box_lift", label=label, checkpoint=f"{folder}/final.pt", seed=0,
                         episodes_per_object=EPISODES, recovery=False, objects=objects, policy={"type": "act"})
    return result.save(folder / "results.json")


def expected_contact(trace_path) -> np.ndarray:
    """The report's documented rule, recomputed: ‖tau_ext‖ > median of the first 5 steps' norms + 5 N·m."""
    with np.load(trace_path) as data:
        norm = np.linalg.norm(data["tau_ext"], axis=1)
    return norm > np.median(norm[:5]) + 5.0


@pytest.fixture
def four_methods(tmp_path):
    """Vision-only and the expert trace every episode without attention; the two force methods trace different
    episodes and share (train, BoxA, 0) and (test, BoxC, 0) only: the figure must show BoxC's episode 0."""
    every = {(s, n, e): make_trace(contact_phases(e), 0, 0, vision="nan") for s, n in OBJECTS for e in range(2)}
    paths = [
        write_method(tmp_path, "ACT (Vision-Only)", every),
        write_method(tmp_path, "ACT (Vision+Force)", {
            ("train", "BoxA", 0): make_trace(contact_phases(0), 0.30, 0.35),
            ("test", "BoxB", 1): make_trace(contact_phases(1), 0.30, 0.35),
            ("test", "BoxC", 0): make_trace(contact_phases(2), 0.30, 0.35)}),
        write_method(tmp_path, "FACTR", {
            ("train", "BoxA", 0): make_trace(contact_phases(0), 0.20, 0.70, success_t=3.5),
            ("test", "BoxB", 0): make_trace(contact_phases(0), 0.20, 0.70, success_t=3.5),
            ("test", "BoxC", 0): make_trace(contact_phases(2), 0.25, 0.75, success_t=3.6)},
            successes={("test", "BoxC", 0)}),
        write_method(tmp_path, "Scripted expert", every, successes=set(every)),
    ]
    return [EvalResults.load(p) for p in paths], paths


def test_every_method_with_force_attention_shows_the_same_unseen_episode(four_methods):
    results, paths = four_methods
    comparison, with_force, left_out = compare(results, paths)
    assert comparison.key == ("test", "BoxC", 0)  # a test object, the first one both force methods traced
    assert [p.label for p in comparison.panels] == with_force == ["ACT (Vision+Force)", "FACTR"]
    assert left_out == comparison.left_out == ["ACT (Vision-Only)", "Scripted expert"]
    for panel, path in zip(comparison.panels, paths[1:3]):
        with np.load(path.parent / "traces" / "BoxC_ep0.npz") as data:
            np.testing.assert_array_equal(panel.alpha_force, data["attention_force"])
            np.testing.assert_array_equal(panel.alpha_vision, data["attention_vision"])  # recorded, not derived
            np.testing.assert_array_equal(panel.t, data["t"])
        assert not panel.vision_derived
    assert [p.outcome for p in comparison.panels] == ["failure", "success"]


def test_an_episode_in_which_every_method_made_contact_is_preferred(tmp_path):
    """The paper's figure is about the moment of contact: of two test episodes both force methods traced, the
    one where only one method touched the object loses to a later one where both did (and train never wins)."""
    none = np.zeros(T, dtype=bool)
    paths = [
        write_method(tmp_path, "ACT (Vision+Force)", {
            ("train", "BoxA", 0): make_trace(contact_phases(0), 0.3, 0.4),
            ("test", "BoxB", 0): make_trace(none, 0.3, 0.4),
            ("test", "BoxC", 1): make_trace(contact_phases(1), 0.3, 0.4)}),
        write_method(tmp_path, "FACTR", {
            ("train", "BoxA", 0): make_trace(contact_phases(0), 0.2, 0.7),
            ("test", "BoxB", 0): make_trace(contact_phases(0), 0.2, 0.7),
            ("test", "BoxC", 1): make_trace(contact_phases(1), 0.2, 0.7)}),
    ]
    comparison, _, _ = compare([EvalResults.load(p) for p in paths], paths)
    assert comparison.key == ("test", "BoxC", 1)
    assert all(p.spans for p in comparison.panels)
    # when no common test episode has contact for everyone, the first common test episode is still shown
    paths[1] = write_method(tmp_path, "FACTR", {
        ("test", "BoxB", 0): make_trace(contact_phases(0), 0.2, 0.7),
        ("test", "BoxC", 1): make_trace(none, 0.2, 0.7)})
    comparison, _, _ = compare([EvalResults.load(p) for p in paths], paths)
    assert comparison.key == ("test", "BoxB", 0)


def test_the_shaded_spans_are_the_contact_steps_of_tau_ext(four_methods):
    results, paths = four_methods
    comparison, _, _ = compare(results, paths)
    fig = draw(comparison)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 2
    for ax, panel, path in zip(axes, comparison.panels, paths[1:3]):
        contact = expected_contact(path.parent / "traces" / "BoxC_ep0.npz")
        assert contact.sum() == 8 + (T - 32)  # both phases of offset 2, the contact rule finds them
        spans = [(p.get_x(), p.get_x() + p.get_width()) for p in ax.patches if p.get_gid() == CONTACT_GID]
        assert len(spans) == 2
        shaded = np.array([any(a <= t < b - 1e-9 for a, b in spans) for t in panel.t])
        np.testing.assert_array_equal(shaded, contact)
        assert spans[-1][1] == pytest.approx(T * DT)  # the phase lasting to the end closes one step after it
        force_line, vision_line = ax.lines[0], ax.lines[1]
        assert to_rgba(force_line.get_color()) == to_rgba("tab:blue")  # the paper's colours
        assert to_rgba(vision_line.get_color()) == to_rgba("tab:orange")
        np.testing.assert_array_equal(force_line.get_ydata(), panel.alpha_force)
    titles = [ax.get_title() for ax in axes]
    assert "ACT (Vision+Force): failure" in titles[0].replace("\n", " ")
    assert "FACTR: success" in titles[1].replace("\n", " ")
    assert "BoxC (test), episode 0" in fig._suptitle.get_text()


def test_the_report_writes_the_figure_beside_the_attention_table(four_methods, tmp_path):
    results, paths = four_methods
    md = write_report(results, tmp_path / "report", results_paths=paths, title="Box lift")
    text = md.read_text()
    png = tmp_path / "report" / FIGURE_NAME
    assert png.stat().st_size > 5000
    section = text.split("## Attention to force")[1].split("\n## ")[0]
    table = [line for line in section.splitlines() if line.startswith("| ")]
    # the table: force methods only; FACTR's 3 traced episodes, one train and two test
    assert [row.split(" | ")[0] for row in table[1:]] == ["| ACT (Vision+Force)", "| FACTR"]
    assert "(1 ep.)" in table[2] and "(2 ep.)" in table[2]
    assert f"]({FIGURE_NAME})" in section  # the figure is referenced next to the table
    assert "BoxC (test), episode 0" in section
    assert "ACT (Vision-Only), Scripted expert" in section


def test_a_report_without_a_force_policy_has_no_figure_and_no_link(tmp_path):
    every = {(s, n, e): make_trace(contact_phases(e), 0, 0, vision="nan") for s, n in OBJECTS for e in range(2)}
    paths = [write_method(tmp_path, "ACT (Vision-Only)", every), write_method(tmp_path, "Scripted expert", every)]
    out = tmp_path / "report"
    out.mkdir()
    (out / FIGURE_NAME).write_bytes(b"left from an earlier report")
    md = write_report([EvalResults.load(p) for p in paths], out, results_paths=paths)
    text = md.read_text()
    assert "attention_compare" not in text and "## Attention to force" not in text
    assert not (out / FIGURE_NAME).exists()
    for link in [part.split(")")[0] for part in text.split("](")[1:]]:
        assert (out / link).is_file(), link  # every image the report names exists


def test_no_episode_common_to_the_force_methods_means_no_figure_and_says_why(tmp_path):
    paths = [write_method(tmp_path, "ACT (Vision+Force)", {("test", "BoxB", 0): make_trace(contact_phases(0), .3, .3)}),
             write_method(tmp_path, "FACTR", {("test", "BoxC", 1): make_trace(contact_phases(0), .2, .7)})]
    md = write_report([EvalResults.load(p) for p in paths], tmp_path / "report", results_paths=paths)
    text = md.read_text()
    assert FIGURE_NAME not in text and not (tmp_path / "report" / FIGURE_NAME).exists()
    assert "No traced episode is common to every method with force attention (ACT (Vision+Force), FACTR)" in text


def test_a_trace_without_vision_attention_draws_one_minus_alpha_f_dashed(tmp_path):
    path = write_method(tmp_path, "FACTR", {("test", "BoxB", 0): make_trace(contact_phases(0), .2, .7,
                                                                            vision="absent")})
    comparison, _, _ = compare([EvalResults.load(path)], [path])
    (panel,) = comparison.panels
    assert panel.vision_derived
    np.testing.assert_allclose(panel.alpha_vision, 1.0 - panel.alpha_force)
    vision_line = draw(comparison).axes[0].lines[1]
    assert vision_line.get_linestyle() == "--" and "1 − α_F" in vision_line.get_label()
    text = write_report([EvalResults.load(path)], tmp_path / "report", results_paths=[path]).read_text()
    assert "Dashed orange: 1 − α_F" in text and f"]({FIGURE_NAME})" in text


def test_factr_report_writes_the_figure_from_results_files(four_methods, tmp_path, capsys):
    from factr_api.cli.app import main

    _, paths = four_methods
    assert main(["report", *map(str, paths), "--out", str(tmp_path / "cli")]) == 0
    assert (tmp_path / "cli" / FIGURE_NAME).stat().st_size > 5000
    assert f"]({FIGURE_NAME})" in (tmp_path / "cli" / "report.md").read_text()
