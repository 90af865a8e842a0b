"""The `factr` command. Each verb lives in `factr_api/cli/commands/<verb>.py` with a `register(app)` function,
discovered here, so a new verb is a new file."""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys

import typer
from rich.console import Console

from factr_api.cli.plugin_verbs import register_missing_plugin_verbs
from factr_api.errors import FactrError

app = typer.Typer(
    name="factr",
    help="Force-aware robot learning: teleoperate, record, train FACTR, evaluate.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console(stderr=True)
_debug = {"on": False}


@app.callback()
def _global(debug: bool = typer.Option(False, "--debug", help="show tracebacks for errors")):
    _debug["on"] = debug or _debug["on"]


def _register_commands() -> None:
    from factr_api.cli import commands

    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(app)


_register_commands()


def _command_name(info) -> str:
    return info.name or info.callback.__name__.replace("_", "-")


def _register_plugin_commands(cli: typer.Typer, manager=None) -> None:
    """Verbs contributed by plugins through `factr_register_commands(cli)`. One plugin's failing hook costs only
    its own verbs, and a plugin never replaces a verb that is already there."""
    import logging

    log = logging.getLogger("factr.cli")
    if manager is None:
        from factr_api.plugins import make_plugin_manager

        manager = make_plugin_manager()
    try:
        manager.registry  # imports the plugins' entry-point modules (kept cheap by convention)
    except Exception as exc:  # pragma: no cover - the manager records load failures itself
        log.warning("plugin commands unavailable: %s", exc)
        return
    pm = manager.pluggy
    plugins = pm.get_plugins()
    for plugin in plugins:
        taken = {_command_name(c) for c in cli.registered_commands}
        before = len(cli.registered_commands)
        others = [p for p in plugins if p is not plugin]
        caller = pm.subset_hook_caller("factr_register_commands", remove_plugins=others)
        try:
            caller(cli=cli)
        except Exception as exc:
            del cli.registered_commands[before:]
            log.warning("plugin %s could not add its commands: %s", pm.get_name(plugin), exc)
            continue
        added = cli.registered_commands[before:]
        del cli.registered_commands[before:]
        for info in added:
            name = _command_name(info)
            if name in taken:
                log.warning("plugin %s tried to add the verb '%s', which exists already; ignored",
                            pm.get_name(plugin), name)
                continue
            taken.add(name)
            cli.registered_commands.append(info)


_register_plugin_commands(app)
# the known plugin verbs whose plugin is missing end with its install hint (factr_api.cli.plugin_verbs)
register_missing_plugin_verbs(app)


def main(argv: list[str] | None = None) -> int:
    from rich.markup import escape

    argv = list(sys.argv[1:] if argv is None else argv)
    _debug["on"] = "--debug" in argv or os.environ.get("FACTR_DEBUG", "") not in ("", "0")
    try:
        app(args=argv, standalone_mode=False)
        return 0
    except FactrError as exc:
        if _debug["on"]:
            console.print_exception()
        # the message is text: a YAML path such as methods[sigma2.5] is not console markup (rich dropped it)
        console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
        return exc.exit_code
    except KeyboardInterrupt:
        console.print("[yellow]interrupted[/]")
        return 130
    except SystemExit as exc:  # typer/click exits (help, usage errors)
        return exc.code if isinstance(exc.code, int) else 1
    except Exception as exc:
        # typer's (vendored) click exceptions: usage errors show themselves, Exit/Abort carry a code.
        name = type(exc).__name__
        if name == "Exit":
            return getattr(exc, "exit_code", 0)
        if name == "Abort":
            return 130
        if hasattr(exc, "show") and hasattr(exc, "exit_code"):
            exc.show()
            return exc.exit_code
        if _debug["on"]:
            raise
        if isinstance(exc, ImportError):
            from factr_api.config.requirements import install_hint

            hint = install_hint(exc)
            if hint is not None:  # a package factr builds on is missing: the user's fix, not a bug
                console.print(f"[bold red]error:[/] {hint}", highlight=False, soft_wrap=True)
                return 2
        console.print(f"[bold red]internal error:[/] {name}: {exc}. This is a bug in factr or a plugin; "
                      "rerun with --debug for the traceback and report it.", highlight=False, soft_wrap=True)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
