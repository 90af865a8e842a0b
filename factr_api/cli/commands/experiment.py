"""`factr experiment` — record once, train every method, evaluate all, write the paper-style report."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    @app.command("experiment", context_settings={"allow_extra_args": True, "ignore_unknown_options": True},
                 add_help_option=False)
    def experiment(ctx: typer.Context):
        """Run an experiment file (examples/experiment_*.yaml); `factr experiment --help` lists its options."""
        from factr_api.experiment import main

        code = main(list(ctx.args), prog="factr experiment")
        if code:
            raise typer.Exit(code)
