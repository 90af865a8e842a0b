"""`factr experiment` — record once, train every method, evaluate all, write the paper-style report."""

from __future__ import annotations

from typing import List, Optional

import typer


def _workers(value: Optional[str]) -> Optional[str]:
    if value is None or value == "auto":
        return value
    try:
        if int(value) >= 1:
            return value
    except ValueError:
        pass
    raise typer.BadParameter(f"'{value}' is not auto or a number of processes >= 1")


def _seeds(value: Optional[str]) -> Optional[str]:
    if value is None:
        return value
    parts = [p for p in value.replace(",", " ").split() if p]
    if not parts or not all(p.isdigit() for p in parts):
        raise typer.BadParameter(f"'{value}' is not a list of seeds; give integers >= 0, e.g. --seeds 0,1,2")
    if len(set(int(p) for p in parts)) != len(parts):
        raise typer.BadParameter(f"'{value}': a seed repeats")
    return value


def register(app: typer.Typer) -> None:
    @app.command("experiment")
    def experiment(
        experiment: str = typer.Argument(..., help="experiment YAML (examples/experiment_*.yaml)"),
        preset: Optional[str] = typer.Option(None, "--preset", help="a preset of the file (cpu, gpu)"),
        overrides: Optional[List[str]] = typer.Option(
            None, "--set",
            help="override (repeatable): base.KEY=VALUE for every method (after the preset's base), e.g. "
                 "base.record.episodes=10; or methods[LABEL].KEY=VALUE for one method, its every candidate "
                 "included, over the method's own set and presets, e.g. "
                 "'methods[FACTR].train.curriculum.scheduler.warmup_steps=10' (quote it for the shell). "
                 "Order, each over the last: base < preset < --set base.* < method set < method preset < "
                 "candidate set < --set methods[LABEL].*; an evaluation pass's set applies on top"),
        out: Optional[str] = typer.Option(
            None, "--out", help="output folder (default: the file's output_dir, suffixed with the preset)"),
        dataset: Optional[str] = typer.Option(
            None, "--dataset", help="dataset folder to use (recorded there when missing or short); default "
                                    "<out>/data. Lets experiments on one task share their demonstrations"),
        methods: Optional[str] = typer.Option(
            None, "--methods", help="comma-separated labels: run only these methods of the file"),
        no_expert: bool = typer.Option(False, "--no-expert", help="leave the scripted-expert reference row out"),
        record_only: bool = typer.Option(False, "--record-only", help="only record the shared dataset"),
        validate: bool = typer.Option(False, "--validate", help="compose and validate every job, then stop"),
        allow_other_commits: bool = typer.Option(
            False, "--allow-other-commits",
            help="write the report even when some reused results were produced by another git commit (the "
                 "report then names each result's commit); default: refuse"),
        seeds: Optional[str] = typer.Option(
            None, "--seeds", callback=_seeds,
            help="run the whole protocol once per seed (comma-separated, e.g. 0,1,2: each its own "
                 "demonstrations, training seed and evaluation episodes, under <out>/seed_<s>/) and pool the "
                 "report's tables; default: the file's seeds:, else one run with base.seed"),
        workers: Optional[str] = typer.Option(
            None, "--workers", callback=_workers,
            help="processes running independent stages at once (auto: one per usable core; 1: all in this "
                 "process, in order); default: the file's workers:, else auto. Results do not depend on it"),
    ):
        """Run an experiment file (examples/experiment_*.yaml): record, train every method, evaluate, report."""
        from factr_api.experiment import ExperimentArgs, run_command

        only = tuple(m.strip() for m in methods.split(",")) if methods else None
        seed_list = tuple(int(p) for p in seeds.replace(",", " ").split()) if seeds else None
        args = ExperimentArgs(experiment, preset, tuple(overrides or ()), out, dataset, only, allow_other_commits,
                              False if no_expert else None, seeds=seed_list)
        code = run_command(args, validate=validate, record_only=record_only,
                           workers=None if workers is None else (workers if workers == "auto" else int(workers)))
        if code:
            raise typer.Exit(code)
