"""Run one of the paper's experiments in simulation: record demonstrations once, train every method on them with
the same hyperparameters and seed, evaluate each on the same seeded episodes, and write the report.

    factr experiment examples/experiment_box_lift.yaml --preset cpu
    factr experiment examples/experiment_pivot.yaml --preset gpu --set base.train.device=cuda

(`python analysis/run_experiment.py ...` is the same command.) `factr validate` accepts experiment files too: it
composes and validates every job of every method, eval pass and preset.

An experiment file holds
- ``base``: a factr job config (without ``job:``), shared by every method;
- ``methods``: ``{label, set: {dotted.key: value}, presets: {name: {dotted.key: value}}}`` — what differs per
  method (e.g. ``train.policy.use_force``), and per method and preset; ``row``/``col`` place a method in a grid
  table (the curriculum ablation);
- ``evals``: evaluation passes run for every method, each ``{name, set}`` (e.g. ``recovery`` sets
  ``eval.recovery: true``); ``tables``: how each pass is reported (``success``, ``recovery``, ``rates``, ``grid``);
- ``presets``: named override sets (``cpu``, ``gpu``) applied to ``base``; ``expert: true`` adds the scripted
  expert as a reference row; ``workers``: processes for independent stages (default ``auto``);
- ``seeds`` (or ``--seeds 0,1,2``): the whole protocol once per seed under ``<out>/seed_<s>/``, pooled in one
  report (`factr_api.experiment_seeds`); without it one run with ``base.seed``, as always;
- a method's ``candidates`` and ``select``: settings chosen between on ``val`` objects, only the pick evaluated
  and reported (`factr_api.experiment_select`).
Every rate in the report has its Wilson 95 % interval and n (`factr_api.experiment_tables`). The format, with
examples: docs/experiments.md. The file is validated by `factr_api.experiment_config.ExperimentConfig`
(`factr schema --experiment`).

Independent stages run in parallel processes when the machine has the cores (`--workers`, default `auto`:
the expert's evaluation beside the recording, the methods' trainings and evaluation passes side by side; see
`factr_api.experiment_tasks`); every stage seeds itself, so the results are those of `--workers 1`.

Everything already done is reused on a rerun (a dataset with enough episodes, a method's final checkpoint, an
eval pass's results.json), so an interrupted run continues where it stopped; the report gives a reused stage the
time it took when it ran (stored with its result), marked reused. ``--set base.x=...`` changes the shared base,
``--set methods[LABEL].x=...`` one method (`factr_api.experiment_overrides`). Exit code 2 with one message for a
bad experiment file or config, like the factr CLI.
"""

from __future__ import annotations

import copy
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from factr_api.errors import ConfigError
from factr_api.experiment_config import CandidateConfig, EvalPassConfig, MethodConfig, _slug, seed_folder
from factr_api.experiment_report import _command_line  # noqa: F401  (the report's command line; tests use it)
from factr_api.experiment_stages import (  # noqa: F401  (_fingerprint, RUN_ONLY_TRAIN_FIELDS: tests use them)
    EXPERT_FOLDER, RUN_ONLY_TRAIN_FIELDS, Stages, _fingerprint)


def _check_slugs(section: str, named: list[tuple[str, str]], out: Path, reserved: dict | None = None) -> None:
    """Labels and names become folder names through `_slug` (which keeps only letters, digits and '_', so
    nothing escapes the output folder); two that slug alike would share a folder and overwrite each other."""
    seen: dict[str, tuple[str, str]] = {}
    for where, text in named:
        slug = _slug(str(text))
        if reserved and slug in reserved:
            raise ConfigError(where, f"{text!r} would be written to {out / slug}, the folder of "
                                     f"{reserved[slug]}; choose another")
        if slug in seen:
            other_where, other = seen[slug]
            raise ConfigError(where, f"{text!r} and {other!r} ({other_where}) would both be written to "
                                     f"{out / slug}; give {section} names that differ in letters or digits")
        seen[slug] = (where, text)


def _overrides(mapping: dict) -> list[str]:
    """``{dotted.key: value}`` -> factr's ``--set`` strings; values written as JSON (valid YAML flow), so types
    and nested mappings survive the YAML parse on the other side."""
    return [f"{key}={json.dumps(value)}" for key, value in (mapping or {}).items()]


def _check_curriculum(job, label: str, candidate: str | None = None) -> None:
    """A warm-up as long as the training would only fail when that method's training starts; say so now."""
    from factr_api.errors import ConfigError

    sched = job.train.curriculum.scheduler
    warm = getattr(sched, "warmup_steps", 0) or 0
    total = getattr(sched, "total_steps", None) or job.train.steps
    if sched is not None and warm >= total:
        where = f"methods[{label}]" + (f".candidates[{candidate}]" if candidate is not None else "")
        raise ConfigError(f"{where}.train.curriculum.scheduler.warmup_steps",
                          f"warm-up of {warm} steps is not shorter than the {total} steps the curriculum runs; "
                          "lower it (e.g. in the method's presets, or for one run with --set "
                          f"'methods[{label}].train.curriculum.scheduler.warmup_steps=N') or train longer")


@dataclass(frozen=True)
class ExperimentArgs:
    """What the command line gave: enough for a worker process to rebuild the same `Experiment`."""

    path: str
    preset: Optional[str] = None
    extra: tuple = ()
    out: Optional[str] = None
    dataset: Optional[str] = None
    only: Optional[tuple] = None
    allow_other_commits: bool = False
    expert: Optional[bool] = None  # None: the file's `expert:`
    seeds: Optional[tuple] = None  # --seeds: overrides the file's `seeds:`
    seed: Optional[int] = None  # one seed's run of a multi-seed experiment (its folder <out>/seed_<s>)

    def build(self) -> "Experiment":
        return Experiment(self.path, self.preset, list(self.extra), self.out, self.dataset,
                          list(self.only) if self.only else None, self.allow_other_commits, self.expert,
                          seeds=list(self.seeds) if self.seeds else None, seed=self.seed)


class Experiment(Stages):
    def __init__(self, path: str, preset: str | None, extra: list[str], out: str | None,
                 dataset: str | None = None, only: list[str] | None = None, allow_other_commits: bool = False,
                 expert: bool | None = None, seeds: list[int] | None = None, seed: int | None = None):
        from factr_api.config import apply_overrides, load_yaml
        from factr_api.errors import ConfigError
        from factr_api.experiment_config import parse_experiment

        self.args = ExperimentArgs(path, preset, tuple(extra), out, dataset, tuple(only) if only else None,
                                   allow_other_commits, expert, tuple(seeds) if seeds else None, seed)
        self.config = parse_experiment(load_yaml(path), path)
        if seeds is not None and len(set(seeds)) != len(seeds):
            raise ConfigError("--seeds", f"seeds repeat: {list(seeds)}")
        # None: the single run with base.seed, as before seeds existed (folders and results unchanged)
        self.seeds = list(seeds) if seeds else self.config.seeds
        self.seed = seed
        self.path = path
        self.preset = preset
        self.allow_other_commits = allow_other_commits
        self.expert = self.config.expert if expert is None else expert
        self.notes: dict[str, list[str]] = {}  # fidelity note -> labels of the methods it applies to
        self.train_commits: dict[str, str | None] = {}  # method label -> commit its checkpoint was trained at
        self.dataset = Path(dataset) if dataset else None
        base = copy.deepcopy(self.config.base)
        presets = self.config.presets
        if preset is not None:
            if preset not in presets:
                raise ConfigError("presets", f"no preset '{preset}'; this file has {sorted(presets) or 'none'}")
            base = apply_overrides(base, _overrides(presets[preset]))
        from factr_api.experiment_overrides import split_overrides

        # --set base.x=... and --set methods[LABEL].x=... from the command line (factr_api.experiment_overrides)
        base_extra, self.method_overrides = split_overrides(extra, [m.label for m in self.config.methods])
        wrapped = apply_overrides({"base": base}, base_extra)
        self.base = wrapped["base"]
        self.out = Path(out or self.config.output_dir or f"runs/{Path(path).stem}")
        if preset is not None and out is None and not self.config.output_dir:
            self.out = self.out.with_name(f"{self.out.name}_{preset}")
        if seed is not None:  # one seed of several: its own demonstrations, training seed and episodes
            self.base["seed"] = seed
            self.out = self.out / seed_folder(seed)
            if self.dataset is not None:
                self.dataset = self.dataset / seed_folder(seed)
        self.methods = list(self.config.methods)
        labels = [m.label for m in self.methods]
        if only:
            unknown = [o for o in only if o not in labels]
            if unknown:
                raise ConfigError("--methods", f"no method {unknown}; the file has {labels}")
            self.methods = [m for m in self.methods if m.label in only]
        reserved = {EXPERT_FOLDER: "the scripted expert's results", "data": "the dataset"}
        reserved.update({seed_folder(s): f"seed {s}'s run" for s in self.seeds or ()})
        _check_slugs("methods", [(f"methods[{i}].label", m.label) for i, m in enumerate(self.config.methods)],
                     self.out, reserved=reserved)
        for i, m in enumerate(self.config.methods):
            _check_slugs(f"methods[{i}].candidates", [(f"methods[{i}].candidates[{j}].name", c.name)
                                                       for j, c in enumerate(m.candidates)], self.out / _slug(m.label))
        self.evals = list(self.config.evals)
        _check_slugs("evals", [(f"evals[{i}].name", e.name) for i, e in enumerate(self.evals)], self.out)
        self.tables = self.config.table_kinds()

    def folder(self, method_slug: str, eval_pass: EvalPassConfig | None = None) -> Path:
        """Where a method's (or the expert's) stage writes: always inside `self.out` (names are slugged)."""
        out = self.out / method_slug
        return out if eval_pass is None else out / _slug(eval_pass.name)

    def validate(self) -> str:
        """Compose and validate every job this experiment would run (record, each method's train and eval
        passes) without running anything; needs `self.registry`. Returns a one-line summary."""
        from factr_api.experiment_select import check_selection

        self.job("record", None)
        for m in self.methods:
            for c in m.candidates or [None]:  # a method with candidates: every one may be the pick
                train_job = self.job("train", m, candidate=c)
                _check_curriculum(train_job, m.label, None if c is None else c.name)
                self._note(m.label, train_job)
                for e in self.evals:
                    self.job("eval", m, e, candidate=c, **{"eval.checkpoint": self.path})
            check_selection(self, m)
        summary = f"{len(self.methods)} methods, {len(self.evals)} eval passes"
        picks = sum(len(m.candidates) for m in self.methods if m.candidates)
        if picks:
            summary += f", {picks} candidates chosen between on their selection sets"
        if self.seeds and self.seed is None:
            summary += f", seeds {', '.join(map(str, self.seeds))}"
        return summary

    def _note(self, label: str, job) -> None:
        from factr_api.fidelity import fidelity_notes

        for note in fidelity_notes(job):
            self.notes.setdefault(note, [])
            if label not in self.notes[note]:
                self.notes[note].append(label)

    def note_lines(self) -> list[str]:
        """How the methods' set-up differs from the paper, one line per difference (`factr validate`, report)."""
        return [f"{', '.join(labels)}: {note}" for note, labels in self.notes.items()]

    def job(self, stage: str, method: MethodConfig | None = None, eval_pass: EvalPassConfig | None = None,
            candidate: CandidateConfig | None = None, **fields):
        """The validated job of one stage for one method (one of its candidates: `candidate`), exits 2 on a bad
        composition."""
        from factr_api.config import apply_overrides, validate_job
        from factr_api.experiment_overrides import check_presets_apply

        data = copy.deepcopy(self.base)
        if method is not None:
            data = apply_overrides(data, _overrides(method.set))
            # per-preset method settings (e.g. a shorter curriculum warm-up for the CPU preset's fewer steps)
            data = apply_overrides(data, _overrides(method.presets.get(self.preset)))
        if candidate is not None:  # one setting of the method to choose from
            check_presets_apply(method.label, self.preset, method.presets.get(self.preset), candidate.name,
                                candidate.set)
            data = apply_overrides(data, _overrides(candidate.set))
        if method is not None:  # --set methods[LABEL].x=...: the command line's word on this method
            data = apply_overrides(data, self.method_overrides.get(method.label, ()))
        if eval_pass is not None:
            data = apply_overrides(data, _overrides(eval_pass.set))
        data = apply_overrides(data, _overrides(fields))
        data["job"] = stage
        data["output_dir"] = str(self.out)
        return validate_job(data, self.registry)

    # -- the jobs of a run ----------------------------------------------------------------------------------
    def dataset_root(self) -> Path:
        return self.dataset or self.out / "data"  # --dataset: share one recording between experiments

    def method(self, label: str) -> MethodConfig:
        return next(m for m in self.methods if m.label == label)

    def eval_pass(self, name: str) -> EvalPassConfig:
        return next(e for e in self.evals if e.name == name)

    def candidate(self, method: MethodConfig, name: str | None) -> CandidateConfig | None:
        return None if name is None else next(c for c in method.candidates if c.name == name)

    def candidate_folder(self, method: MethodConfig, candidate: CandidateConfig) -> Path:
        return self.folder(_slug(method.label)) / "candidates" / _slug(candidate.name)

    def train_job(self, method: MethodConfig, candidate: CandidateConfig | None = None):
        folder = self.folder(_slug(method.label)) if candidate is None else self.candidate_folder(method, candidate)
        return self.job("train", method, candidate=candidate,
                        **{"train.dataset": str(self.dataset_root()), "train.output": str(folder / "train")})

    def record_job(self):
        return self.job("record", None, **{"record.root": str(self.dataset_root())})

    def run(self, console, only_record: bool = False, workers=None) -> Path:
        """Record, train every method, evaluate each, write the report. `workers` (default: the file's
        `workers:`, itself `auto`): how many processes run independent stages at once; 1 runs everything
        here, in order. The results do not depend on it."""
        from factr_api.cli.common import registry
        from factr_api.experiment_tasks import plan_tasks, run_plan

        self.registry = registry()
        self.out.mkdir(parents=True, exist_ok=True)
        if self.seeds and self.seed is None:  # the whole protocol once per seed, pooled in one report
            from factr_api.experiment_seeds import run_seeds

            return run_seeds(self, console, only_record, workers)
        self.compose()
        record_job = self.record_job()
        if only_record:
            self._record(record_job, console)
            return self.dataset_root()
        tasks = plan_tasks(self)
        outcome = run_plan(self, tasks, self.config.workers if workers is None else workers, console)
        run = self.collect(outcome.results)
        self.train_commits.update(run.train_commits)
        return self._report(run.results, run.paths, outcome.timings, console, cpu=outcome.cpu,
                            selections=run.selections, reused=outcome.reused)

    def compose(self) -> None:
        """Compose every job first: a bad method fails before an hour of training."""
        from factr_api.experiment_select import check_selection

        for m in self.methods:
            for c in m.candidates or [None]:
                train_job = self.train_job(m, c)
                _check_curriculum(train_job, m.label, None if c is None else c.name)
                self._note(m.label, train_job)
            check_selection(self, m)

    def collect(self, outcome_results: dict, prefix: str = ""):
        """This run's results (`SeedRun`) from what its tasks returned (task keys carry `prefix`)."""
        from factr_api.experiment_select import load_selection
        from factr_api.experiment_seeds import SeedRun
        from factr_api.report import EvalResults

        run = SeedRun(seed=int(self.base.get("seed", 0)), results={e.name: [] for e in self.evals},
                      paths={e.name: [] for e in self.evals})
        for e in self.evals:  # the report's row order: the expert, then the methods in the file's order
            keys = ([f"expert/{e.name}"] if self.expert else []) + [f"eval/{m.label}/{e.name}" for m in self.methods]
            for key in keys:
                path = Path(outcome_results[prefix + key])
                run.results[e.name].append(EvalResults.load(path))
                run.paths[e.name].append(path)
        for m in self.methods:
            if m.candidates:
                selection = load_selection(self, m)
                run.selections[m.label] = selection
                run.train_commits[m.label] = self._trained_at(self.train_job(m, self.candidate(m, selection.pick)))
                for c in m.candidates:  # the choice rests on every candidate's training and val evaluation
                    run.train_commits[f"{m.label} [{c.name}]"] = self._trained_at(self.train_job(m, c))
            else:
                run.train_commits[m.label] = self._trained_at(self.train_job(m))
        return run

    # -- one stage each, as the run's tasks call them (in this process or a worker) -------------------------
    def run_stage(self, kind: str, console, label: str | None = None, pass_name: str | None = None,
                  candidate: str | None = None) -> str | None:
        """Run one stage: `record`, `train` (method `label`, its candidate `candidate`), `select` (evaluate
        candidate `candidate` of method `label` on the selection's objects), `eval` (method `label`, pass
        `pass_name`, on the checkpoint that method's training stamped; for a method with candidates, the one
        its selection picks), `expert` (pass `pass_name`). Returns the checkpoint (train) or results.json path
        (select, eval, expert) as a string, so it can come back from a worker process; how long the stage took
        (or, reused, took when it ran) is left in `self.stage_time`."""
        self.stage_time = None
        if kind == "record":
            self._record(self.record_job(), console)
            return None
        if kind == "train":
            method = self.method(label)
            return self._train(self.train_job(method, self.candidate(method, candidate)), console)
        if kind == "select":
            from factr_api.experiment_select import evaluate_candidate

            method = self.method(label)
            return str(evaluate_candidate(self, method, self.candidate(method, candidate), console))
        if kind == "eval":
            method = self.method(label)
            pick = None
            if method.candidates:
                from factr_api.experiment_select import choose_and_record

                pick = choose_and_record(self, method, console)
            checkpoint = self._finished_checkpoint(self.train_job(method, pick))
            return str(self._eval(method, _slug(label), self.eval_pass(pass_name), checkpoint, console,
                                  candidate=pick)[1])
        if kind == "expert":
            return str(self._expert(self.eval_pass(pass_name), console)[1])
        raise ValueError(f"unknown experiment stage {kind!r}")

    # -- report (factr_api/experiment_report.py) ------------------------------------------------------------
    def _report(self, results, paths, timings, console, cpu: dict | None = None, selections=None,
                runs=None, reused=()) -> Path:
        """The report of one run (`results`, `paths`: per eval pass, in row order), or of several seeds' runs
        (`runs`: `SeedRun`s, pooled)."""
        from factr_api.experiment_report import write_experiment_report
        from factr_api.experiment_seeds import SeedRun

        if runs is None:
            runs = [SeedRun(seed=int(self.base.get("seed", 0)), results=results, paths=paths,
                            selections=selections or {})]
        return write_experiment_report(self, runs, timings, console, cpu, reused=reused)


def is_experiment(data: dict) -> bool:
    """An experiment file (rather than a job file) has `base:` and `methods:` at the top level."""
    return isinstance(data, dict) and "base" in data and "methods" in data and "job" not in data


def validate_file(path: str, registry, notes: list | None = None) -> str:
    """Validate an experiment file for no preset and for each of its presets; a summary line, or ConfigError.
    `notes` (a list) receives how each preset's set-up differs from the paper."""
    exp = Experiment(path, None, [], None)
    presets = [None] + sorted(exp.config.presets)
    for preset in presets:
        exp = Experiment(path, preset, [], None)
        exp.registry = registry
        summary = exp.validate()
        if notes is not None:
            notes += [f"preset {preset or '(none)'}: {line}" for line in exp.note_lines()]
    return f"{summary}, presets: {', '.join(p for p in presets if p) or 'none'}"


def run_command(args: ExperimentArgs, *, validate: bool = False, record_only: bool = False, workers=None,
                console=None) -> int:
    """What `factr experiment` does once its options are parsed (factr_api/cli/commands/experiment.py).
    Errors are raised (FactrError: the CLI prints one message and exits with its code)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    # One intra-op thread: on a small, shared CPU box torch's default thread pool oversubscribes the cores and
    # a training step ran ~6x slower (measured: 3.3 s vs 0.35 s per step on 2 loaded cores). Set
    # OMP_NUM_THREADS yourself to override (e.g. on a GPU host with many cores). Worker processes inherit it.
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if console is None:
        from rich.console import Console

        console = Console(stderr=True)
    exp = args.build()
    if validate:
        from factr_api.cli.common import registry

        exp.registry = registry()
        console.print(f"{args.path}: valid ({exp.validate()})")
        for line in exp.note_lines():
            console.print(f"note: {line}", highlight=False, soft_wrap=True)
        return 0
    exp.run(console, only_record=record_only, workers=workers)
    return 0


def main(argv=None, prog: str | None = None) -> int:
    """`factr experiment ARGS` (for `python analysis/run_experiment.py` and tests): the CLI verb's own parser,
    messages and exit codes."""
    from factr_api.cli.app import main as factr_main

    return factr_main(["experiment", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
