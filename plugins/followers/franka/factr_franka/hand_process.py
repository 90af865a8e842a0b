"""The Franka Hand's helper process: the hand's pylibfranka commands (`grasp`, `move`) block for the whole
finger motion, so they run here, never in the teleop loop's process.

stdin: the config JSON line, then ``["target", x]`` (normalised 0 open .. 1 closed) and ``["stop"]`` lines.
Messages out (JSON lines on an inherited fd): ``["ready", info]``, ``["state", width, max_width, grasped, t]``,
``["error", category, text]``. The hand is binary: above `close_above` it grasps, below `open_below` it opens;
between the two it keeps doing what it did (hysteresis, so a trembling trigger does not chatter).
"""

from __future__ import annotations

import json
import os
import select
import sys
import time

from factr_franka import errors


def _read_first_line(fd: int) -> tuple[bytes, bytes, bytes]:
    data = b""
    while b"\n" not in data:
        chunk = os.read(fd, 4096)
        if not chunk:
            break
        data += chunk
    return data.partition(b"\n")


def main(config: dict, send, parent_pid: int, commands: "_Commands") -> None:
    hand = config["gripper"]
    try:
        import pylibfranka as fr

        gripper = fr.Gripper(config["robot_ip"])
        if hand["homing"]:
            gripper.homing()
        state = gripper.read_once()
        send(["ready", {"max_width": state.max_width}])
        closed = None
        wanted = None
        while True:
            for message in commands.pending(timeout=0.02):
                if message[0] == "stop":
                    return
                if message[0] == "target":
                    wanted = float(message[1])
            if os.getppid() != parent_pid:
                return
            if wanted is not None:
                if wanted >= hand["close_above"] and closed is not True:
                    closed = True
                    # success means "something is between the fingers or they closed fully"
                    gripper.grasp(0.0, hand["speed"], hand["force"], 0.005, state.max_width)
                elif wanted <= hand["open_below"] and closed is not False:
                    closed = False
                    gripper.move(state.max_width, hand["speed"])
            state = gripper.read_once()
            send(["state", state.width, state.max_width, bool(state.is_grasped), time.monotonic()])
    except BaseException as exc:  # noqa: BLE001 - report every failure
        category, text = errors.describe(exc, config["robot_ip"])
        send(["error", category, "gripper: " + text])


class _Commands:
    """Non-blocking line reader on stdin's file descriptor (not sys.stdin: its buffer would hide lines from
    select)."""

    def __init__(self, fd: int, already: bytes = b""):
        self.fd = fd
        self.buffer = already
        self.closed = False

    def pending(self, timeout: float) -> list:
        if not self.closed and b"\n" not in self.buffer:
            ready, _, _ = select.select([self.fd], [], [], timeout)
            if ready:
                chunk = os.read(self.fd, 4096)
                if chunk:
                    self.buffer += chunk
                else:
                    self.closed = True
        *lines, self.buffer = self.buffer.split(b"\n")
        out = [json.loads(line) for line in lines if line.strip()]
        if self.closed and not out:
            out.append(["stop"])  # the parent closed our stdin: it is gone or closing
        return out


def _entry() -> None:
    first, _, rest = _read_first_line(0)
    config = json.loads(first)
    parent_pid, fd = int(sys.argv[1]), int(sys.argv[2])
    out = os.fdopen(fd, "w", buffering=1)

    def send(message) -> None:
        try:
            out.write(json.dumps(message) + "\n")
            out.flush()
        except (BrokenPipeError, OSError):
            pass

    try:
        main(config, send, parent_pid, _Commands(0, rest))
    finally:
        out.close()


if __name__ == "__main__":
    _entry()
