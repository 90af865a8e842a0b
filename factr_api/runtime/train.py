"""The train stage: resolve the dataset and output folder, then hand the job to the policy plugin's `train`.

The dataset is, in order: `train.dataset`, what a record stage of this job wrote (`state["dataset"]`), then
`record.root`. The checkpoint the plugin returns is stored as `state["checkpoint"]` for a following eval stage.
"""

from __future__ import annotations

from pathlib import Path

from factr_api.errors import ConfigError


def resolve_dataset(job, state: dict) -> Path:
    if job.train.dataset is not None:
        return Path(job.train.dataset)
    if state.get("dataset") is not None:
        return Path(state["dataset"])
    if job.record is not None:
        return Path(job.record.root)
    raise ConfigError("train.dataset", "no dataset: set train.dataset or add a record: section")


def run(job, registry, console, state: dict) -> None:
    if job.train is None:
        raise ConfigError("train", "this config has no train: section")
    dataset = resolve_dataset(job, state)
    output = Path(job.train.output) if job.train.output is not None else Path(job.output_dir) / "train"
    resolved = job.model_copy(update={"train": job.train.model_copy(update={"dataset": dataset, "output": output})})
    policy_cls = registry.get("policy", job.train.policy.type, "train.policy").cls
    if job.train.threads is not None:
        _limit_torch_threads(job.train.threads)
    with _progress(console) as progress:
        checkpoint = policy_cls.train(resolved, registry, progress)
    state["checkpoint"] = str(checkpoint)
    console.print(f"checkpoint: {checkpoint}")


def _limit_torch_threads(threads: int) -> None:
    """On shared CPUs torch's one-thread-per-core pool oversubscribes cores other work holds (a 2-core machine
    with a simulation running trains ~10x slower); a policy plugin without torch simply does not need it."""
    try:
        import torch
    except ImportError:
        return
    torch.set_num_threads(threads)


class _progress:
    """A rich progress bar given to the plugin as `progress(step, total, metrics)`."""

    def __init__(self, console):
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        self._bar = Progress(TextColumn("train"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                             TextColumn("{task.fields[info]}"), console=console, transient=False)
        self._task = None

    def __enter__(self):
        self._bar.__enter__()
        return self

    def __exit__(self, *exc):
        return self._bar.__exit__(*exc)

    def __call__(self, step: int, total: int, metrics: dict) -> None:
        if self._task is None:
            self._task = self._bar.add_task("train", total=total, info="")
        info = " ".join(f"{k} {v:.4g}" for k, v in metrics.items())
        self._bar.update(self._task, completed=step, info=info)
