"""The attention section of a report whose rows pool several seeds (a multi-seed `factr experiment`,
docs/experiments.md: each seed's results under ``<out>/seed_<s>/``, pooled per method and set). Hand-made traces in
the evaluator's format (tests/report/test_attention_figure.py), two seeds with the same relative trace names
(``traces/<object>_ep<e>.npz``) but other values, so a trace resolved against the wrong seed's folder gives other
numbers:

- the "Attention to force" table pools every seed's traced episodes, each read beside its own seed's
  results.json; its numbers are recomputed here from the trace files with the documented contact rule (torque
  norm above the median of its first 5 steps by 5 N·m), not through the module under test;
- the attention figure is one seed's episode (the first seed's: a seeded episode is the same for every method only
  within one seed), and the report says which;
- a report of one seed is byte for byte the report written without seed information.
"""

from __future__ import annotations

from factr_api.experiment_seeds import pool
from factr_api.report import EvalResults, write_report
from factr_api.report.attention_figure import FIGURE_NAME
from tests.report.expected_attention import expected_cell
from tests.report.test_attention_figure import contact_phases, make_trace, write_method

# per seed and method: the traced (set, object, episode) keys. The force methods share (test, BoxC, 0) in seed 0
# and (test, BoxB, 0) in seed 1: a figure drawn from seed 1 would name BoxB.
TRACED = {
    0: {"ACT (Vision+Force)": [("train", "BoxA", 0), ("test", "BoxB", 0), ("test", "BoxC", 0)],
        "FACTR": [("train", "BoxA", 0), ("test", "BoxC", 0), ("test", "BoxC", 1)]},
    1: {"ACT (Vision+Force)": [("train", "BoxA", 0), ("test", "BoxB", 0), ("test", "BoxB", 1)],
        "FACTR": [("train", "BoxA", 0), ("test", "BoxB", 0)]},
}
LABELS = ["ACT (Vision-Only)", "ACT (Vision+Force)", "FACTR"]


def _seed(root, seed: int):
    """Seed `seed`'s rows (in LABELS order) and results paths under root/seed_<seed>/."""
    paths = []
    for m, label in enumerate(LABELS):
        if label == "ACT (Vision-Only)":
            traced = {("test", "BoxC", 0): make_trace(contact_phases(0), 0, 0, vision="nan")}
        else:  # attention levels that differ per seed, method and episode
            traced = {key: make_trace(contact_phases(key[2]), 0.1 + 0.2 * seed + 0.05 * m + 0.01 * k,
                                      0.5 + 0.15 * seed - 0.05 * m + 0.02 * k)
                      for k, key in enumerate(TRACED[seed][label])}
        path = write_method(root / f"seed_{seed}", label, traced)
        result = EvalResults.load(path)
        result.seed = seed
        paths.append(result.save(path))
    return [EvalResults.load(p) for p in paths], paths


def _section(text: str) -> str:
    return text.split("## Attention to force")[1].split("\n## ")[0]


def test_the_table_pools_every_seeds_traces_and_the_figure_is_the_first_seeds(tmp_path):
    (rows0, paths0), (rows1, paths1) = _seed(tmp_path, 0), _seed(tmp_path, 1)
    pooled = [pool([a, b]) for a, b in zip(rows0, rows1)]
    md = write_report(pooled, tmp_path / "report", results_paths=paths0,
                      seed_results=[(0, rows0, paths0), (1, rows1, paths1)])
    section = _section(md.read_text())
    assert "over the traced episodes of every seed (seeds 0, 1, pooled" in section
    for i, label in enumerate(LABELS[1:], start=1):
        sources = [(rows0[i], paths0[i]), (rows1[i], paths1[i])]
        row = f"| {label} | {expected_cell(sources, 'train')} | {expected_cell(sources, 'test')} |"
        assert row in section, (row, section)
    # the episode counts: both seeds' traced episodes
    assert "| ACT (Vision+Force) | " in section and "(4 ep.)" in section and "(3 ep.)" in section
    assert "ACT (Vision-Only)" not in section.split("\n\n")[2]  # no force attention: no table row
    # the figure: seed 0's common episode (seed 1's would be BoxB), named with its seed
    assert "BoxC (test), episode 0 of seed 0" in section and "BoxB (test), episode 0" not in section
    assert "seed 0, the first" in section
    assert f"]({FIGURE_NAME})" in section and (tmp_path / "report" / FIGURE_NAME).is_file()
    # without the seeds' rows the pooled rows give only the first seed's traces (what the report showed before)
    old = _section(write_report(pooled, tmp_path / "old", results_paths=paths0).read_text())
    first = [(rows0[2], paths0[2])]
    assert f"| FACTR | {expected_cell(first, 'train')} | {expected_cell(first, 'test')} |" in old


def test_a_single_seed_report_is_the_report_without_seed_information(tmp_path):
    rows, paths = _seed(tmp_path, 0)
    plain = write_report(rows, tmp_path / "plain", results_paths=paths)
    one = write_report(rows, tmp_path / "one", results_paths=paths, seed_results=[(0, rows, paths)])
    assert one.read_text() == plain.read_text()
    section = _section(plain.read_text())
    assert "over the traced episodes, before/without contact" in section and "seed" not in section
    assert "BoxC (test), episode 0," in section
    sources = [(rows[2], paths[2])]
    assert f"| FACTR | {expected_cell(sources, 'train')} | {expected_cell(sources, 'test')} |" in section
