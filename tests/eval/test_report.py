"""The report generator reproduces the paper's tables from results JSON files holding the paper's counts."""

import json

import numpy as np
import pytest

from factr_api.errors import FactrError
from factr_api.report import Count, EvalResults, grid_table, rate_table, recovery_table, success_table, write_report
from factr_api.report.results import FORMAT

# Appendix F, box lift: Box1 is the training box, Box2..Box7 the test boxes; 10 trials each.
PAPER_BOX_LIFT = {
    "ACT (Vision-Only)": [10, 7, 1, 1, 6, 3, 1],
    "ACT (Vision+Force)": [10, 2, 4, 4, 10, 10, 5],
    "FACTR": [10, 8, 7, 10, 10, 10, 10],
}


def results_json(label, counts, trials=10, recovery=None):
    """A results file as the eval runtime writes it: one episode entry per trial."""
    objects = []
    for i, k in enumerate(counts):
        name, group = f"Box{i + 1}", "train" if i == 0 else "test"
        episodes = []
        for e in range(trials):
            ep = {"index": e, "seed": 1000 * i + e, "success": e < k, "duration_s": 12.0,
                  "time_to_success_s": 6.0 if e < k else None, "recovery_success": None, "trace": None, "note": ""}
            if recovery is not None and e < k:
                ep["recovery_success"] = e < recovery[i]
            episodes.append(ep)
        objects.append({"name": name, "set": group, "episodes": episodes})
    return {"format": FORMAT, "task": "box_lift", "label": label, "checkpoint": f"runs/{label}/final.pt", "seed": 0,
            "episodes_per_object": trials, "recovery": recovery is not None, "objects": objects,
            "policy": {"type": "act"}, "versions": {"factr": "0.1.0"}, "created": "2026-12-12T10:00:00Z"}


def write_all(tmp_path, **kw):
    paths = []
    for label, counts in PAPER_BOX_LIFT.items():
        p = tmp_path / f"{label.replace(' ', '_').replace('(', '').replace(')', '')}.json"
        p.write_text(json.dumps(results_json(label, counts, **kw)))
        paths.append(p)
    return paths


def test_success_table_matches_the_papers_box_lift_table(tmp_path):
    results = [EvalResults.load(p) for p in write_all(tmp_path)]
    table = success_table(results).splitlines()
    assert table[0] == ("| Method | Box1 (train) | Box2 (test) | Box3 (test) | Box4 (test) | Box5 (test) | "
                        "Box6 (test) | Box7 (test) | Train Avg | Test Avg |")
    assert table[2] == "| ACT (Vision-Only) | 10/10 | 7/10 | 1/10 | 1/10 | 6/10 | 3/10 | 1/10 | 100.0% | 31.7% |"
    assert table[3] == "| ACT (Vision+Force) | 10/10 | 2/10 | 4/10 | 4/10 | 10/10 | 10/10 | 5/10 | 100.0% | 58.3% |"
    assert table[4] == "| FACTR | 10/10 | 8/10 | 7/10 | 10/10 | 10/10 | 10/10 | 10/10 | 100.0% | 91.7% |"


def test_results_round_trip_and_summary(tmp_path):
    (path,) = write_all(tmp_path)[:1]
    res = EvalResults.load(path)
    again = tmp_path / "again.json"
    res.save(again)
    data = json.loads(again.read_text())
    assert data["summary"]["test"] == {"successes": 19, "trials": 60, "rate": pytest.approx(19 / 60)}
    assert data["objects"][1]["successes"] == 7
    assert EvalResults.load(again).to_dict() == data


def test_recovery_counts_only_episodes_whose_first_attempt_succeeded(tmp_path):
    # 5 trials per object, like the paper's recovery test; vision-only recovers 4 of its 10 first successes
    data = results_json("ACT (Vision-Only)", [5, 3, 2, 0, 4, 1, 0], trials=5, recovery=[4, 1, 1, 0, 1, 1, 0])
    res = EvalResults.from_dict(data)
    assert str(res.recovery_count("train")) == "4/5"
    assert str(res.recovery_count("test")) == "4/10"
    lines = recovery_table([res]).splitlines()
    assert lines[0] == "| Method | Train Objects | Test Objects |"
    assert lines[2] == "| ACT (Vision-Only) | 4/5 | 4/10 |"


def test_rate_and_grid_tables():
    pivot = {"FACTR": ([9, 9], [6, 5, 10, 7, 10]), "NoiseAug": ([9, 8], [5, 5, 7, 6, 9])}
    results = []
    for label, (train, test) in pivot.items():
        data = results_json(label, train + test)
        for i, o in enumerate(data["objects"]):
            o["set"] = "train" if i < 2 else "test"
        results.append(EvalResults.from_dict(data))
    lines = rate_table(results).splitlines()
    assert lines[0] == "|  | FACTR | NoiseAug |"
    assert lines[2] == "| Train (%) | 90.0 | 85.0 |"
    assert lines[3] == "| Test (%) | 76.0 | 64.0 |"
    grid = grid_table({("Linear", "pixel/blur"): Count(19, 25)}, ["Constant", "Linear"], ["pixel/blur", "latent/blur"])
    assert grid.splitlines()[2] == "| Constant | — | — |"
    assert grid.splitlines()[3] == "| Linear | 19/25 | — |"


def test_write_report_with_plots(tmp_path):
    paths = write_all(tmp_path, trials=2)
    # a traced episode: the report draws its torque/attention figure
    data = json.loads(paths[2].read_text())
    t = np.linspace(0, 4, 40)
    np.savez(tmp_path / "trace.npz", t=t, tau_ext=np.outer(np.clip(t - 2, 0, None), np.ones(14)), arms=2,
             attention_force=np.clip(t / 4, 0, 1), attention_vision=1 - np.clip(t / 4, 0, 1),
             success_t=3.5, perturb_t=np.nan)
    data["objects"][0]["episodes"][0]["trace"] = "trace.npz"
    paths[2].write_text(json.dumps(data))
    results = [EvalResults.load(p) for p in paths]
    md = write_report(results, tmp_path / "report", results_paths=paths, title="Box lift")
    text = md.read_text()
    assert text.startswith("# Box lift")
    assert "| FACTR | 2/2 |" in text
    assert (tmp_path / "report" / "success.png").stat().st_size > 1000
    assert (tmp_path / "report" / "plots" / "factr_Box1_ep0.png").stat().st_size > 1000
    assert "plots/factr_Box1_ep0.png" in text


def test_bad_results_files(tmp_path):
    with pytest.raises(FactrError, match="does not exist"):
        EvalResults.load(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "something-else"}')
    with pytest.raises(FactrError, match="not a factr evaluation result"):
        EvalResults.load(bad)
    bad.write_text(json.dumps({"format": FORMAT, "task": "box_lift"}))
    with pytest.raises(FactrError, match="malformed"):
        EvalResults.load(bad)


def test_force_attention_is_split_at_contact(tmp_path):
    from factr_api.report.attention import episode_attention, summarise

    t = np.arange(0, 4, 0.1)
    contact = t >= 2.0
    tau = np.where(contact[:, None], 12.0, 0.3) * np.ones((len(t), 7))  # ~0.8 N·m at rest, 32 N·m in contact
    trace = {"t": t, "tau_ext": tau, "attention_force": np.where(contact, 0.7, 0.2)}
    assert episode_attention(trace) == pytest.approx((0.2, 0.7))
    assert episode_attention({"t": t, "tau_ext": tau, "attention_force": np.full(len(t), np.nan)}) is None
    np.savez(tmp_path / "trace.npz", **trace)
    data = results_json("FACTR", [1], trials=1)
    data["objects"][0]["episodes"][0]["trace"] = "trace.npz"
    (tmp_path / "r.json").write_text(json.dumps(data))
    assert summarise(EvalResults.load(tmp_path / "r.json"), tmp_path / "r.json") == \
        {"train": (pytest.approx(0.2), pytest.approx(0.7), 1)}
    md = write_report([EvalResults.load(tmp_path / "r.json")], tmp_path / "rep", results_paths=[tmp_path / "r.json"])
    assert "| FACTR | 0.20 / 0.70 (1 ep.) |" in md.read_text()
