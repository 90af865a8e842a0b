"""`factr teleop` — run the teleop stage of a config (whatever its `job:` says)."""

from __future__ import annotations

from typing import List, Optional

import typer

SET_HELP = "override a field: --set a.b.c=value (repeatable)"


def register(app: typer.Typer) -> None:
    @app.command("teleop")
    def teleop(config: str = typer.Argument(..., help="job YAML file with arms (leader + follower)"),
               set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP)):
        """Bilateral teleoperation with force feedback. Keys: q stop, e or space soft e-stop; SIGUSR1 e-stops."""
        from rich.console import Console

        from factr_api.cli.common import load
        from factr_api.runtime import teleop as stage

        job, reg = load(config, set_)
        stage.run(job, reg, Console(stderr=True), {})
