"""Finding the serial adapter: list ports, spot the one that appears when the adapter is plugged in, and probe
a port for servos."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Optional

from factr_dynamixel.latency import read_latency_timer


@dataclass(frozen=True)
class PortInfo:
    device: str
    description: str
    hwid: str
    latency_ms: Optional[int]  # USB latency timer, None when not a USB serial adapter


def list_serial_ports() -> list[PortInfo]:
    from serial.tools import list_ports

    return [PortInfo(p.device, p.description or "", p.hwid or "", read_latency_timer(p.device))
            for p in sorted(list_ports.comports(), key=lambda p: p.device)]


def detect_new_port(lister: Callable[[], list[str]], timeout_s: float = 30.0, poll_s: float = 0.2,
                    sleep: Callable[[float], None] = time.sleep) -> tuple[str, str]:
    """Wait until the set of ports changes. Returns ("added" | "removed", device); raises TimeoutError.

    The operator either plugs the adapter in (a device appears) or unplugs it (one disappears): both identify
    it, so the command works whatever state the adapter was in when it started."""
    before = set(lister())
    waited = 0.0
    while waited < timeout_s:
        sleep(poll_s)
        waited += poll_s
        now = set(lister())
        if now - before:
            return "added", sorted(now - before)[0]
        if before - now:
            return "removed", sorted(before - now)[0]
    raise TimeoutError(f"no serial port appeared or disappeared within {timeout_s:.0f} s")


def probe(port: str, baudrate: int) -> dict[int, int]:
    """Servo ID -> model number of everything answering a broadcast ping on `port`."""
    from factr_dynamixel.bus import DynamixelBus

    bus = DynamixelBus(port, baudrate).open()
    try:
        return bus.broadcast_ping()
    finally:
        bus.close()
