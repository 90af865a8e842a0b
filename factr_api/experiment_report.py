"""The experiment's report: one section per evaluation pass (the tables its `tables:` asks for), the command, the
commit every result comes from (refused when they differ, unless --allow-other-commits), the set-up's
differences from the paper, the wall times; and ``experiment.json`` beside it."""

from __future__ import annotations

import os
import platform
import sys
from pathlib import Path

from factr_api.experiment_config import GridConfig


def check_provenance(exp, results: dict) -> list[str]:
    """Every result in the tables must come from the commit this run is at (the evaluation's results.json
    and the training's stamp both record theirs): a rerun reuses finished work, which may be older code.
    Refused with a ConfigError (exit 2) unless `allow_other_commits`; then the report names each one's commit.
    Returns the report's provenance lines."""
    from factr_api.errors import ConfigError
    from factr_api.provenance import COMMIT_KEY, TREE_KEY, current_commit, short, source_version

    here = current_commit()
    if here is None:
        return ["Commit: unknown (factr is not running from a git checkout); the results' commits were not "
                "checked.", ""]
    origins = []  # (what, commit)
    for name, res in results.items():
        for r in res:
            origins.append((f"{r.label} / {name} (evaluation)", r.versions.get(COMMIT_KEY)))
    for label, commit in exp.train_commits.items():
        origins.append((f"{label} (training)", commit))
    other = [(what, c) for what, c in origins if c != here]
    tree = source_version().get(TREE_KEY)
    lines = [f"Commit: `{here}`" + (" (with uncommitted changes to tracked files)" if tree == "modified"
                                    else "") + ".", ""]
    if not other:
        return lines
    listing = "; ".join(f"{what}: {short(c)}" for what, c in other)
    if not exp.allow_other_commits:
        raise ConfigError(
            "--allow-other-commits",
            f"{len(other)} result(s) of this report were produced by another commit than the current "
            f"{short(here)} (reused from an earlier run): {listing}. Delete their folders under {exp.out} "
            "to redo them at this commit, or pass --allow-other-commits to write the report anyway (it then "
            "names each result's commit)")
    return lines + ["Results from other commits (written with --allow-other-commits):", ""] + \
        [f"- {what}: `{c or 'not recorded'}`" for what, c in other] + [""]

def table(exp, kind: str, res: list, learned: list) -> str:
    """One table of an eval pass, from its rows (pooled over the seeds), every rate with its interval."""
    from factr_api.errors import ConfigError
    from factr_api.experiment_tables import grid_table, rate_table, recovery_table, success_table
    from factr_api.report.tables import ordered_sets

    if kind == "success":
        return success_table(res, ordered_sets(res))
    if kind == "recovery":
        return recovery_table(res)
    if kind == "rates":
        return rate_table(learned)
    if kind == "grid":
        grid = exp.config.grid or GridConfig()
        cells = {}
        for m, r in zip(exp.methods, learned):
            if m.row is not None and m.col is not None:
                c = r.set_count(grid.set)
                cells[(m.row, m.col)] = (c.successes, c.trials)
        return (f"Successes on the {grid.set} objects.\n\n"
                + grid_table(cells, grid.rows, grid.cols, grid.corner)
                + "\n\n" + success_table(res, ordered_sets(res)))
    raise ConfigError("tables", f"unknown table kind '{kind}'; use success, recovery, rates or grid")


def _selection_lines(exp, runs) -> list[str]:
    from factr_api.experiment_select import selection_table

    picks = [(run.seed if len(runs) > 1 else None, run.selections[m.label])
             for m in exp.methods if m.candidates for run in runs]
    if not picks:
        return []
    rules = sorted({f"{m.label}: highest success rate on the '{m.select.objects}' objects, a tie to the candidate "
                    f"listed first" for m in exp.methods if m.candidates})
    return ["## Choices made on objects nobody reports on", "",
            "Each candidate was trained and evaluated on the selection objects only; the pick alone was evaluated "
            "in the tables above (" + "; ".join(rules) + ").", "", selection_table(picks), ""]


REUSED_NOTE = ("(reused): this run reused the stage's finished result from an earlier run; its times are the "
               "ones the stage took when it ran, stored with its result. \"reused, time not recorded\": the "
               "result comes from a run made before stages stored their times. The total is this run's own time "
               "(a reused stage counts only its reuse check).")


def time_rows(timings: dict, cpu: dict, reused) -> list[str]:
    """The wall-time table's rows: a reused stage's stored times marked `(reused)`, or that they were not
    recorded (never the 0.0 s of the reuse check)."""
    rows = []
    for name, wall in timings.items():
        c = cpu.get(name)
        if name not in reused:
            rows.append(f"| {name} | {wall} | {'' if c is None else c} |")
        elif wall is None:
            rows.append(f"| {name} | reused, time not recorded | |")
        else:
            rows.append(f"| {name} | {wall} (reused) | {'' if c is None else c} |")
    return rows


def write_experiment_report(exp, runs, timings, console, cpu: dict | None = None, reused=()) -> Path:
    """The report folder (tables of every eval pass, pooled over `runs` — one `SeedRun` per seed — with their
    intervals and, for several seeds, each seed's rate; the choices between candidates; provenance; wall
    times, `reused` stages' from the run that made them) and experiment.json."""
    from factr_api.data.files import atomic_write_json
    from factr_api.experiment_seeds import pooled_rows
    from factr_api.experiment_tables import INTERVALS_NOTE, seed_table
    from factr_api.report import EvalResults, write_report
    from factr_api.report.tables import ordered_sets

    first = exp.evals[0].name
    everything = {f"{name}" + (f" (seed {run.seed})" if len(runs) > 1 else ""): rows
                  for run in runs for name, rows in run.results.items()}
    for run in runs:  # the choices rest on the candidates' evaluations on the selection objects
        for label, selection in run.selections.items():
            key = f"{label} selection" + (f" (seed {run.seed})" if len(runs) > 1 else "")
            everything[key] = [EvalResults.load(c.results) for c in selection.candidates]
    provenance = check_provenance(exp, everything)
    sections = []
    pooled = {e.name: pooled_rows(runs, e.name) for e in exp.evals}
    for e in exp.evals:
        name = e.name
        kinds = exp.tables.get(name, "success")
        res = pooled[name]
        learned = [r for r in res if r.label != "Scripted expert"]
        sections.append(f"## {e.title or name}\n")
        for kind in [kinds] if isinstance(kinds, str) else kinds:
            sections.append(table(exp, kind, res, learned))
            sections.append("")
        if len(runs) > 1:
            sections += ["Per seed (success rate in %, successes/trials), and the mean of the seeds' rates with "
                         "its Student-t 95 % interval:", "",
                         seed_table([(run.seed, run.results[name]) for run in runs], ordered_sets(res)), ""]
    seeds = [run.seed for run in runs]
    seed_text = (f"seed: {seeds[0]}" if len(runs) == 1 else
                 f"seeds: {', '.join(map(str, seeds))} (each its own demonstrations, training seed and "
                 "evaluation episodes; tables pool them)")
    lines = [f"Command: `{_command_line()}`", "",
             f"Experiment file: `{exp.path}`; preset: `{exp.preset}`; {seed_text}; "
             f"output: `{exp.out}`. Machine: {platform.machine()}, {os.cpu_count()} CPU(s), "
             f"Python {platform.python_version()}; training device: `{_train_device(exp)}`"
             + ("" if _train_device(exp).startswith("cuda") else " (not a GPU)") + ".", ""]
    lines += provenance
    if exp.notes:
        lines += ["Unlike the paper:", ""] + [f"- {line}" for line in exp.note_lines()] + [""]
    if exp.config.notes:
        lines += [exp.config.notes.strip(), ""]
    lines += [INTERVALS_NOTE, ""]
    lines += sections
    lines += _selection_lines(exp, runs)
    cpu = cpu or {}
    # CPU s: the CPU time of the process that ran the stage (with --workers > 1, stages overlap in wall time)
    lines += ["## Wall time", "", "| stage | s | CPU s |", "|:---|---:|---:|"] + time_rows(timings, cpu, reused)
    if any(name in timings for name in reused):
        lines += ["", REUSED_NOTE]
    # plots and the runs table: the pooled rows, whose traces (plotted episodes) are the first seed's; the
    # attention table pools every seed's traces (each beside its seed's results file), its figure is the first
    # seed's episode
    paths = runs[0].paths[first]
    report = write_report(pooled[first], exp.out / f"report_{Path(exp.path).stem}",
                          title=exp.config.title,
                          results_paths=paths, preamble="\n".join(lines), tables=False,
                          seed_results=[(run.seed, run.results[first], run.paths[first]) for run in runs])
    # timings/cpu_s: seconds (a reused stage's from the run that made it; null where that run stored none);
    # reused: the stages whose result an earlier run made
    saved = {"experiment": exp.path, "preset": exp.preset, "timings": timings, "cpu_s": cpu,
             "reused": [name for name in timings if name in reused]}
    if len(runs) == 1:
        saved["results"] = {k: [str(p) for p in v] for k, v in runs[0].paths.items()}
    else:
        saved["seeds"] = seeds
        saved["results"] = {k: {str(run.seed): [str(p) for p in run.paths[k]] for run in runs}
                            for k in runs[0].paths}
    selections = {label: {str(run.seed): run.selections[label].to_dict() for run in runs}
                  for label in runs[0].selections}
    if selections:
        saved["selections"] = selections
    atomic_write_json(exp.out / "experiment.json", saved)
    console.print(f"[bold green]report:[/] {report}")
    return report


def _train_device(exp) -> str:
    train = exp.base.get("train") if isinstance(exp.base, dict) else None
    return str((train or {}).get("device", "cpu"))


def _command_line() -> str:
    """How this run was started, as one could type it again: `factr ...` for the console script, `python
    script ...` otherwise; arguments quoted where the shell needs it (labels have spaces and commas)."""
    import shlex

    program, args = sys.argv[0], sys.argv[1:]
    head = ["factr"] if Path(program).name == "factr" else ["python", program]
    return shlex.join(head + args)
