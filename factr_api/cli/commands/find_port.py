"""`factr find-port` — which serial device is the Dynamixel adapter (needs the factr-dynamixel plugin)."""

from __future__ import annotations

from typing import Optional

import typer

from factr_api.errors import FactrError

NEEDS_PLUGIN = "`factr {verb}` needs the Dynamixel plugin, which is not installed: pip install factr-dynamixel"


def _import_ports():
    try:
        from factr_dynamixel import ports
    except ImportError:
        raise FactrError(NEEDS_PLUGIN.format(verb="find-port")) from None
    return ports


def register(app: typer.Typer) -> None:
    @app.command("find-port")
    def find_port(
        detect: bool = typer.Option(False, "--detect", help="unplug or plug in the adapter to identify its port"),
        timeout: float = typer.Option(30.0, "--timeout", help="seconds to wait with --detect"),
        probe: Optional[str] = typer.Option(None, "--probe", help="broadcast-ping the servos on this port"),
        baudrate: int = typer.Option(4_000_000, "--baudrate", help="bus speed for --probe"),
    ):
        """List serial ports (with their USB latency timer), detect the adapter as it is plugged in, or probe a
        port for servos."""
        ports = _import_ports()
        if probe:
            from factr_dynamixel.control_table import model_name_for_number

            found = ports.probe(probe, baudrate)
            if not found:
                raise FactrError(f"no servo answered on {probe} at {baudrate} bit/s; check power, cable and baud rate")
            for dxl_id, number in sorted(found.items()):
                typer.echo(f"ID {dxl_id:3d}  {model_name_for_number(number)}")
            return
        if detect:
            typer.echo(f"Unplug or plug in the USB adapter now (waiting up to {timeout:.0f} s)...")
            try:
                change, device = ports.detect_new_port(lambda: [p.device for p in ports.list_serial_ports()],
                                                       timeout_s=timeout)
            except TimeoutError as exc:
                raise FactrError(f"{exc}; is the adapter's USB cable connected to this computer?") from None
            typer.echo(f"The adapter is {device} ({change}). Put `port: {device}` in the leader config.")
            return
        found = ports.list_serial_ports()
        if not found:
            typer.echo("No serial ports found. Plug in the adapter, or run `factr find-port --detect`.")
            return
        from factr_dynamixel.latency import latency_fix

        for p in found:
            lat = "" if p.latency_ms is None else f"  latency {p.latency_ms} ms"
            typer.echo(f"{p.device}  {p.description}  [{p.hwid}]{lat}")
            if p.latency_ms is not None and p.latency_ms > 1:
                typer.echo(f"  fix the latency: {latency_fix(p.device)}")
