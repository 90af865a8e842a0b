"""`factr plugins` — what is installed, who provides it, and what failed to load."""

from __future__ import annotations

import json

import typer


def register(app: typer.Typer) -> None:
    @app.command("plugins")
    def plugins(as_json: bool = typer.Option(False, "--json", help="print a JSON array")):
        """List every registered plugin type with its distribution, and the ones that failed to load."""
        from factr_api.cli.common import registry

        reg = registry()
        rows = [
            {"kind": r.kind, "type": r.type_name, "distribution": r.distribution, "version": r.version, "error": None}
            for r in reg.all()
        ]
        rows += [
            {
                "kind": f.kind,
                "type": f.type_name,
                "distribution": f.distribution,
                "version": f.version,
                "error": f.error + (f" (fix: {f.fix})" if f.fix else ""),
            }
            for f in reg.failures
        ]
        if as_json:
            typer.echo(json.dumps(rows, indent=2))
            return
        from rich.console import Console
        from rich.table import Table

        table = Table(title="factr plugins")
        for col in ("kind", "type", "distribution", "version", "error"):
            table.add_column(col)
        for row in rows:
            table.add_row(*[str(row[c] or "") if c != "error" else (row[c] or "") for c in row],
                          style="red" if row["error"] else None)
        Console().print(table)
