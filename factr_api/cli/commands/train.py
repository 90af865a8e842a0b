"""`factr train CONFIG`: run only the train stage of a job config."""

from __future__ import annotations

from typing import List, Optional

import typer

SET_HELP = "override a field: --set a.b.c=value (repeatable)"


def register(app: typer.Typer) -> None:
    @app.command("train")
    def train(config: str = typer.Argument(..., help="job YAML file with a train: section"),
              set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP)):
        """Train the policy of a config's train: section (dataset: train.dataset, else record.root)."""
        from rich.console import Console

        from factr_api.cli.common import load
        from factr_api.runtime import train as train_stage

        job, reg = load(config, set_)
        console = Console(stderr=True)
        train_stage.run(job, reg, console, {})
