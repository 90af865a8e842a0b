"""An experiment over several seeds (``seeds: [0, 1, 2]`` or ``--seeds 0,1,2``): the whole protocol once per seed
— its own demonstrations (recorded with that seed), its own training seed, its own seeded evaluation episodes,
the same episodes for every method within a seed — each under ``<out>/seed_<s>/`` exactly as a single run would
write it, all seeds' stages in one task graph (so `--workers` keeps every core busy across seeds), and one
report that pools the results per method and object set and shows each seed's rate beside them.

A seed's run is an `Experiment` built with `seed=s` (`ExperimentArgs.seed`), so a worker process rebuilds it
from the command line's arguments like any other stage, and everything finished is reused on a rerun (a seed's
dataset, a method's checkpoint, an evaluation whose config fingerprint matches): adding a seed to the list runs
only the new seed's stages.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence


@dataclass
class SeedRun:
    """One seed's results: per eval pass, the rows (expert first, then the methods) and their results files;
    the selections of methods with candidates; the commit each training was made at."""

    seed: int
    results: dict = field(default_factory=dict)      # pass name -> [EvalResults]
    paths: dict = field(default_factory=dict)        # pass name -> [Path]
    selections: dict = field(default_factory=dict)   # method label -> Selection
    train_commits: dict = field(default_factory=dict)


def seed_runs(exp) -> list:
    """The experiment of each seed (`exp.seeds`), sharing `exp`'s registry."""
    subs = []
    for s in exp.seeds:
        sub = dataclasses.replace(exp.args, seed=s).build()
        sub.registry = exp.registry
        subs.append(sub)
    return subs


def run_seeds(exp, console, only_record: bool = False, workers=None) -> Path:
    from factr_api.experiment_tasks import plan_tasks, run_plan

    subs = seed_runs(exp)
    for sub in subs:  # every seed's jobs compose before anything runs
        sub.compose()
        sub.record_job()
    for sub in subs:
        for note, labels in sub.notes.items():
            exp.notes.setdefault(note, [l for l in labels])
    if only_record:
        for sub in subs:
            sub._record(sub.record_job(), console)
        return exp.out
    tasks = []
    for sub in subs:
        tasks += plan_tasks(sub, prefix=f"seed{sub.seed}/")
    outcome = run_plan(exp, tasks, exp.config.workers if workers is None else workers, console)
    runs = [sub.collect(outcome.results, prefix=f"seed{sub.seed}/") for sub in subs]
    for run in runs:
        exp.train_commits.update({f"{label} (seed {run.seed})": c for label, c in run.train_commits.items()})
    return exp._report(None, None, outcome.timings, console, cpu=outcome.cpu, runs=runs, reused=outcome.reused)


def pool(results: Sequence) -> object:
    """One `EvalResults` holding every seed's episodes of one method and pass, object by object (objects in the
    order first met). Set counts of the pooled result are the sums over seeds. Episode traces and videos are
    kept only for the first seed's episodes (they are stored relative to that seed's results file): the report
    plots those; its attention table reads every seed's traces from the seeds' own rows (`write_report`'s
    `seed_results`)."""
    if not results:
        raise ValueError("pool needs at least one result")
    first = results[0]
    merged = copy.deepcopy(first)
    # the report's "Seeds:" line lists them all (the pooled result is never saved)
    merged.seed = first.seed if len(results) == 1 else ", ".join(str(r.seed) for r in results)
    merged.objects = []
    by_key = {}
    for i, r in enumerate(results):
        for o in r.objects:
            key = (o.name, o.set)
            if key not in by_key:
                by_key[key] = dataclasses.replace(o, episodes=[])
                merged.objects.append(by_key[key])
            for ep in o.episodes:
                ep = dataclasses.replace(ep)
                if i > 0:
                    ep.trace, ep.video = None, None
                by_key[key].episodes.append(ep)
    # episodes_per_object stays the per-seed count: the report reads "Episodes per object: 2. Seeds: 3, 4."
    return merged


def pooled_rows(runs: Sequence[SeedRun], pass_name: str) -> list:
    """The pass's rows pooled over the seeds (row i of every seed is the same method)."""
    rows = [run.results[pass_name] for run in runs]
    return [pool([row[i] for row in rows]) for i in range(len(rows[0]))]
