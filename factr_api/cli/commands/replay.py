"""`factr replay` — send a recorded episode's actions to the follower(s) of a config."""

from __future__ import annotations

import json
from typing import List, Optional

import typer

SET_HELP = "override a field: --set a.b.c=value (repeatable)"


def register(app: typer.Typer) -> None:
    @app.command("replay")
    def replay(dataset: str = typer.Argument(..., help="dataset folder (LeRobot v3.0)"),
               config: str = typer.Argument(..., help="job YAML whose arms' followers replay the actions"),
               episode: int = typer.Option(0, "--episode", "-e", help="episode index"),
               feature: str = typer.Option("action.sent", "--feature", help="action.sent or action"),
               set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP)):
        """Replay an episode through the safety supervisor (slow start-up alignment, step clamp, joint limits).
        Prints a JSON summary: tracking error, and in simulation whether the replay succeeds."""
        from factr_api.cli.common import load
        from factr_api.runtime.replay import replay as run_replay

        job, reg = load(config, set_)
        typer.echo(json.dumps(run_replay(job, reg, dataset, episode, feature), indent=2))
