"""The USB serial latency timer: FTDI-based adapters (U2D2, USB2Dynamixel) buffer received bytes for up to
`latency_timer` ms (16 by default) before handing them to the host, which caps a request/response loop at
~30 Hz per transaction. Setting it to 1 ms is what makes a 500 Hz-1 kHz leader loop possible."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

RECOMMENDED_MS = 1


def sysfs_root() -> Path:
    # overridable so tests (and unusual systems) can point at another tree
    return Path(os.environ.get("FACTR_SYSFS_ROOT", "/sys"))


def tty_name(port: str) -> str:
    """``/dev/serial/by-id/usb-FTDI...`` -> ``ttyUSB0`` (follows symlinks)."""
    try:
        return Path(os.path.realpath(port)).name
    except OSError:
        return Path(port).name


def latency_timer_path(port: str) -> Path:
    return sysfs_root() / "bus" / "usb-serial" / "devices" / tty_name(port) / "latency_timer"


def read_latency_timer(port: str) -> Optional[int]:
    """The latency timer in ms, or None when the port is not a USB serial adapter (a pty, a native UART)."""
    try:
        return int(latency_timer_path(port).read_text().strip())
    except (OSError, ValueError):
        return None


def latency_fix(port: str) -> str:
    name = tty_name(port)
    return (
        f"echo {RECOMMENDED_MS} | sudo tee {latency_timer_path(port)}   (until the adapter is unplugged); "
        "to make it permanent add the udev rule "
        f"'ACTION==\"add\", SUBSYSTEM==\"usb-serial\", DRIVER==\"ftdi_sio\", ATTR{{latency_timer}}=\"{RECOMMENDED_MS}\"' "
        f"to /etc/udev/rules.d/99-dynamixel-latency.rules and replug {name}"
    )


def latency_advice(port: str) -> Optional[str]:
    """A one-paragraph warning with the fix when the timer is above 1 ms, else None."""
    value = read_latency_timer(port)
    if value is None or value <= RECOMMENDED_MS:
        return None
    return (
        f"the USB latency timer of {tty_name(port)} is {value} ms: every bus transaction waits up to {value} ms, "
        f"so the leader loop cannot run at 500 Hz. Fix: {latency_fix(port)}"
    )
