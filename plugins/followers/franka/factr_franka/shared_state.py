"""The block of shared memory between a follower and its control process.

A small file in /dev/shm, memory-mapped by both processes (the control process is a plain subprocess, so
nothing depends on how the user's main module is written). Each side writes only its own fields, under its
own generation counter (a seqlock): the writer makes the counter odd, writes, makes it even; a reader copies
and retries when the counter moved or was odd. Nobody ever waits on the other process, so a stalled parent
can never stall the 1 kHz loop.
"""

from __future__ import annotations

import mmap
import os
import tempfile

import numpy as np

DOF = 7

# name -> length. "parent_gen" guards the parent's fields, "child_gen" the control process's.
_LAYOUT = (
    ("parent_gen", 1),
    ("target_q", DOF),
    ("target_seq", 1),  # incremented on every command()
    ("hold_seq", 1),  # incremented on every hold()
    ("stop", 1),  # 1 = finish the motion and exit
    ("child_gen", 1),
    ("state_t", 1),  # time.monotonic() of the last state (one clock for both processes)
    ("q", DOF),
    ("dq", DOF),
    ("tau_ext", DOF),
    ("tau_cmd", DOF),
    ("q_ref", DOF),
    ("ticks", 1),
    ("recoveries", 1),
)
_SIZE = sum(n for _, n in _LAYOUT) * 8
PARENT_FIELDS = ("target_q", "target_seq", "hold_seq", "stop")


class SharedBlock:
    def __init__(self, path: str, create: bool):
        self.path = path
        fd = os.open(path, os.O_RDWR | (os.O_CREAT if create else 0), 0o600)
        try:
            if create:
                os.ftruncate(fd, _SIZE)
            self._mm = mmap.mmap(fd, _SIZE)
        finally:
            os.close(fd)
        flat = np.frombuffer(self._mm, dtype=np.float64)
        self._views, offset = {}, 0
        for name, n in _LAYOUT:
            self._views[name] = flat[offset : offset + n]
            offset += n

    @classmethod
    def create(cls) -> "SharedBlock":
        folder = "/dev/shm" if os.path.isdir("/dev/shm") else None
        fd, path = tempfile.mkstemp(prefix="factr-franka-", dir=folder)
        os.close(fd)
        return cls(path, create=True)

    @classmethod
    def attach(cls, path: str) -> "SharedBlock":
        return cls(path, create=False)

    def unlink(self) -> None:
        try:
            os.unlink(self.path)
        except FileNotFoundError:
            pass

    def close(self) -> None:
        self._views = {}
        try:
            self._mm.close()
        except BufferError:  # a numpy view still alive somewhere; the OS frees it with the process
            pass

    def view(self, name: str) -> np.ndarray:
        return self._views[name]

    def get(self, name: str) -> float:
        return float(self._views[name][0])

    def write(self, gen: str, **values) -> None:
        """Write fields as one update under generation counter `gen` ("parent_gen" or "child_gen")."""
        counter = self._views[gen]
        counter[0] += 1  # odd: writing
        for name, value in values.items():
            self._views[name][:] = value
        counter[0] += 1  # even: consistent

    def read(self, gen: str, *names: str, tries: int = 50) -> dict | None:
        """Copies of `names` taken while no write under `gen` was in progress; None if it never settled."""
        counter = self._views[gen]
        for _ in range(tries):
            before = counter[0]
            if before % 2:
                continue
            out = {n: self._views[n].copy() for n in names}
            if counter[0] == before:
                return out
        return None
