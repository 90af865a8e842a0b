"""`factr record` — run the record stage of a config: collect episodes into `record.root`."""

from __future__ import annotations

from typing import List, Optional

import typer

SET_HELP = "override a field: --set a.b.c=value (repeatable), e.g. --set record.episodes=2"


def register(app: typer.Typer) -> None:
    @app.command("record")
    def record(config: str = typer.Argument(..., help="job YAML file with arms and a record: section"),
               set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP)):
        """Record demonstrations (LeRobot v3.0 dataset, episode-atomic, resumed when it exists).
        Keys: n next episode, r re-record, q stop, e soft e-stop."""
        from rich.console import Console

        from factr_api.cli.common import load
        from factr_api.errors import ConfigError
        from factr_api.runtime import record as stage

        job, reg = load(config, set_)
        if job.record is None:
            raise ConfigError("record", "this config has no record: section (root, episodes, fps)")
        stage.run(job, reg, Console(stderr=True), {})
