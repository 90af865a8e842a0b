"""The serial side of the bus: dynamixel-sdk's PortHandler made honest about time, and the errors opening a
port can give, in words a user can act on."""

from __future__ import annotations

import errno
import select
import termios
from typing import Optional

import serial
from dynamixel_sdk import PortHandler

# what a vanished serial device raises from pyserial/termios calls
IO_ERRORS = (OSError, serial.SerialException, termios.error)


class LowLatencyPort(PortHandler):
    """PortHandler with an honest timeout, a sleeping read and an exclusive open."""

    def __init__(self, port_name: str, latency_ms: float, margin_ms: float, fixed_timeout_ms: Optional[float]):
        super().__init__(port_name)
        self.latency_ms = latency_ms
        self.margin_ms = margin_ms
        self.fixed_timeout_ms = fixed_timeout_ms

    def setupPort(self, cflag_baud):
        if self.is_open:
            self.closePort()
        # exclusive=True takes an flock on the device, so a second program (or a second leader) cannot
        # interleave packets with ours
        self.ser = serial.Serial(port=self.port_name, baudrate=self.baudrate, bytesize=serial.EIGHTBITS,
                                 timeout=0, exclusive=True)
        self.is_open = True
        self.ser.reset_input_buffer()
        self.tx_time_per_byte = (1000.0 / self.baudrate) * 10.0
        return True

    def setPacketTimeout(self, packet_length):
        self.packet_start_time = self.getCurrentTime()
        wire = self.tx_time_per_byte * packet_length
        if self.fixed_timeout_ms is not None:
            self.packet_timeout = wire + self.fixed_timeout_ms
        else:
            self.packet_timeout = wire + 2.0 * self.latency_ms + self.margin_ms

    def readPort(self, length):
        if self.ser.in_waiting == 0:
            left_ms = self.packet_timeout - self.getTimeSinceStart()
            if left_ms > 0:
                select.select([self.ser.fileno()], [], [], left_ms / 1000.0)
        return self.ser.read(length)


def ports_hint() -> str:
    try:
        from serial.tools import list_ports

        found = [p.device for p in list_ports.comports()]
    except Exception:  # listing is only a hint
        found = []
    listed = f"Serial ports present: {', '.join(found)}." if found else "No USB serial port is present."
    return f"{listed} Run `factr find-port` to find the adapter."


def describe_open_error(port: str, exc: Exception) -> str:
    code = getattr(exc, "errno", None)
    text = str(exc)
    if code == errno.EACCES or "Permission denied" in text:
        return (f"no permission to open {port}. Add yourself to the dialout group "
                "(sudo usermod -aG dialout $USER, then log in again)")
    if "lock" in text.lower() or code in (errno.EBUSY, errno.EAGAIN, errno.EWOULDBLOCK):
        return (f"serial port {port} is busy: another program has it open (another factr session, Dynamixel "
                f"Wizard, a serial monitor). Close it, or find it with `fuser {port}`")
    return f"cannot open serial port {port}: {text}"
