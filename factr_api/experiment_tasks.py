"""An experiment run as a graph of independent stages (factr_api.runtime.parallel): the recording, the scripted
expert's evaluation passes (which need no dataset, so they run beside the recording), each method's training
(after the recording) and each method's evaluation passes (after its training).

With one worker the tasks run in this process in the serial order (record, expert, then per method: train,
evaluate), printing as they go. With more, each runs in a worker process that rebuilds the same `Experiment`
from the command line's arguments and writes its console output to ``<out>/logs/<task>.log``; this process
prints one line when a task starts and when it ends.

An evaluation pass is one task, not split further: its episodes share the rig, and an episode starts from what
the previous one left in it (the bimanual collision filter's state is not reset between episodes), so splitting a
pass over processes would change its results.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from factr_api.experiment_stages import StageTime
from factr_api.runtime.parallel import Task, max_parallelism, resolve_workers, run_tasks

# Rough seconds per unit at the CPU preset on one core (benchmarks/experiment_profile.py): they only decide
# which ready task starts first (the longest remaining chain), never what a task computes.
COST_RECORD_EPISODE_S = 12.0
COST_TRAIN_SAMPLE_S = 0.26 / 32
COST_EVAL_EPISODE_S = 12.0
OBJECTS_PER_SET = 3.5


@dataclass
class PlanOutcome:
    results: dict = field(default_factory=dict)   # task key -> what its stage returned
    timings: dict = field(default_factory=dict)   # report name -> wall seconds, in the serial order
    cpu: dict = field(default_factory=dict)       # report name -> CPU seconds of the process that ran it
    workers: int = 1
    # report names of stages that reused an earlier run's result: their timings are that run's (None: not
    # recorded), not this run's reuse check
    reused: list = field(default_factory=list)


def _eval_cost(job) -> float:
    cfg = job.eval
    per_episode = COST_EVAL_EPISODE_S * (2.0 if cfg.recovery else 1.0)
    return cfg.episodes * len(cfg.object_sets) * OBJECTS_PER_SET * per_episode


def plan_tasks(exp, prefix: str = "") -> list[Task]:
    """The run's tasks in the serial order. Keys: ``record``, ``expert/<pass>``, ``train/<label>``,
    ``eval/<label>/<pass>``; for a method with candidates ``train/<label>/<candidate>`` and
    ``select/<label>/<candidate>`` (its evaluation on the selection set), and its ``eval/<label>/<pass>`` waits
    for every candidate's selection task. `prefix` goes before every key, timing name and description (one
    seed's run of several: ``seed3/``)."""
    from factr_api.experiment_select import selection_job

    fn = "factr_api.experiment_tasks:run_task"
    where = f" [{prefix.rstrip('/')}]" if prefix else ""

    def task(key, stage, label=None, pass_name=None, candidate=None, after=(), cost=1.0, timing="", what=""):
        return Task(prefix + key, fn, (exp.args, stage, label, pass_name, candidate),
                    after=tuple(prefix + a for a in after), cost=cost,
                    info={"timing": prefix + timing, "what": what + where, "exp": exp})

    record_job = exp.record_job()
    tasks = [task("record", "record", cost=record_job.record.episodes * COST_RECORD_EPISODE_S,
                  timing="record_s", what="record")]
    if exp.expert:
        for e in exp.evals:
            job = exp.job("eval", None, e, **{"eval.checkpoint": str(exp.path)})
            tasks.append(task(f"expert/{e.name}", "expert", pass_name=e.name, cost=0.5 * _eval_cost(job),
                              timing=f"eval_s/Scripted expert/{e.name}",
                              what=f"evaluate the scripted expert ({e.name})"))
    for m in exp.methods:
        trained = [f"train/{m.label}"]
        for c in m.candidates:
            cfg = exp.train_job(m, c).train
            tasks.append(task(f"train/{m.label}/{c.name}", "train", m.label, candidate=c.name, after=("record",),
                              cost=cfg.steps * cfg.batch_size * COST_TRAIN_SAMPLE_S,
                              timing=f"train_s/{m.label} [{c.name}]", what=f"train {m.label} [{c.name}]"))
            job, _ = selection_job(exp, m, c, str(exp.path))
            tasks.append(task(f"select/{m.label}/{c.name}", "select", m.label, candidate=c.name,
                              after=(f"train/{m.label}/{c.name}",), cost=_eval_cost(job),
                              timing=f"select_s/{m.label} [{c.name}]",
                              what=f"evaluate {m.label} [{c.name}] on the {m.select.objects} objects"))
        if m.candidates:
            trained = [f"select/{m.label}/{c.name}" for c in m.candidates]
        else:
            cfg = exp.train_job(m).train
            tasks.append(task(f"train/{m.label}", "train", m.label, after=("record",),
                              cost=cfg.steps * cfg.batch_size * COST_TRAIN_SAMPLE_S,
                              timing=f"train_s/{m.label}", what=f"train {m.label}"))
        for e in exp.evals:
            job = exp.job("eval", m, e, candidate=m.candidates[0] if m.candidates else None,
                          **{"eval.checkpoint": str(exp.path)})
            tasks.append(task(f"eval/{m.label}/{e.name}", "eval", m.label, e.name, after=tuple(trained),
                              cost=_eval_cost(job), timing=f"eval_s/{m.label}/{e.name}",
                              what=f"evaluate {m.label} ({e.name})"))
    return tasks


def _log_path(out: Path, key: str) -> Path:
    from factr_api.experiment_config import _slug

    return out / "logs" / f"{_slug(key)}.log"


def run_task(args, kind: str, label, pass_name, candidate=None) -> Any:
    """A task in a worker process: the same experiment, rebuilt from the command line's arguments, runs one
    stage; its console output goes to the task's log file."""
    from rich.console import Console

    from factr_api.cli.common import registry

    exp = args.build()
    exp.registry = registry()
    key = "/".join(p for p in (kind, label, pass_name, candidate) if p)
    root = exp.out
    if args.seed is not None:  # one seed's run: its logs beside the others', where the parent says they are
        key, root = f"seed{args.seed}/{key}", exp.out.parent
    log = _log_path(root, key)
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "w") as f:
        console = Console(file=f, width=120, force_terminal=False, soft_wrap=True)
        return _timed_stage(exp, kind, console, label, pass_name, candidate)


def _timed_stage(exp, kind: str, console, label, pass_name, candidate):
    from factr_api.experiment_stages import StageResult

    value = exp.run_stage(kind, console, label, pass_name, candidate)
    return StageResult(value, exp.stage_time)


def run_plan(exp, tasks: list[Task], workers_setting, console) -> PlanOutcome:
    """Run the tasks with `workers_setting` (auto or a number) processes; with 1, here and in order."""
    import os

    from rich.markup import escape  # labels and seeds in [brackets] are text, not console markup

    n = resolve_workers(workers_setting, max_parallelism(tasks))
    outcome = PlanOutcome(workers=n)
    t_start = time.perf_counter()
    if n > 1:
        console.print(f"running the experiment's {len(tasks)} stages in {n} worker processes; each writes its "
                      f"output to {exp.out / 'logs'}", highlight=False)

    def started(task: Task) -> None:
        if n > 1:
            console.print(f"[{time.perf_counter() - t_start:6.0f} s] start  {escape(task.info['what'])}  "
                          f"(log: {_log_path(exp.out, task.key)})", highlight=False)

    spent_cpu: list[float] = []  # this run's own CPU seconds per task (a reused stage: its reuse check)

    def done(task: Task, result, seconds: float, cpu_s: float) -> None:
        name, took = task.info["timing"], result.time  # every task returns a StageResult (_timed_stage)
        spent_cpu.append(cpu_s)
        if took is None:  # a stage that measured nothing itself: the task's time as run_tasks saw it
            took = StageTime(seconds, cpu_s)
        # a stage that ran reports its job's own time, the time stored with its result, so that a rerun
        # reusing it reports the same numbers; a reused one reports that stored time
        rounded = lambda v: None if v is None else round(v, 1)  # noqa: E731
        outcome.timings[name], outcome.cpu[name] = rounded(took.wall_s), rounded(took.cpu_s)
        if took.reused:
            outcome.reused.append(name)
        if n > 1:
            what = escape(task.info["what"])
            console.print(f"[{time.perf_counter() - t_start:6.0f} s] done   {what} in {seconds:.0f} s"
                          + (" (reused)" if took.reused else "") + _summary(task, result.value),
                          highlight=False)

    def here(task: Task):
        _, kind, label, pass_name, candidate = task.args
        return _timed_stage(task.info.get("exp", exp), kind, console, label, pass_name, candidate)

    threads = int(os.environ["OMP_NUM_THREADS"]) if os.environ.get("OMP_NUM_THREADS", "").isdigit() else None
    results = run_tasks(tasks, n, threads=threads, on_start=started, on_done=done, run_here=here)
    outcome.results = {key: result.value for key, result in results.items()}
    order = [t.info["timing"] for t in tasks]  # the report lists stages in the serial order, not as they ended
    outcome.timings = {k: outcome.timings[k] for k in order if k in outcome.timings}
    outcome.cpu = {k: outcome.cpu[k] for k in order if k in outcome.cpu}
    outcome.reused = [k for k in order if k in outcome.reused]
    total = f"total_wall_s ({n} worker{'s' if n > 1 else ''})"
    # the total is this run's own: its wall time, and the CPU time its tasks spent (whatever the workers)
    outcome.timings[total] = round(time.perf_counter() - t_start, 1)
    outcome.cpu[total] = round(sum(spent_cpu), 1)
    return outcome


def _summary(task: Task, result) -> str:
    if "eval/" not in task.key and "expert/" not in task.key and "select/" not in task.key or result is None:
        return ""
    from factr_api.report import EvalResults

    try:
        res = EvalResults.load(Path(result))
        return ": " + ", ".join(f"{s} {res.set_count(s)}" for s in res.set_names())
    except Exception:  # a summary line must never fail the run; the report reads the file again
        return ""
