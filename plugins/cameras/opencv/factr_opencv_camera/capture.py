"""A background capture thread with "latest frame" reads: control loops never wait on a camera.

`LatestFrame` runs `grab()` (which blocks on the device for the next exposure) in a daemon thread and keeps
only the newest result with its timestamp and a counter. `read()` copies nothing and waits for nothing: it
returns the newest `Frame`, or raises `DeviceError` when the thread died or the newest frame is stale.
"""

from __future__ import annotations

import threading
import time
from typing import Callable, Optional

import numpy as np

from factr_api.errors import DeviceError
from factr_api.interfaces import Camera
from factr_api.types import Frame


class EndOfStream(Exception):
    """`grab()` raises this when a finite source (a video file without looping) is exhausted."""


class LatestFrame:
    def __init__(self, name: str, grab: Callable[[], np.ndarray], stale_after_s: float,
                 clock: Callable[[], float] = time.monotonic):
        self.name = name
        self._grab = grab
        self._stale_after_s = stale_after_s
        self._clock = clock
        self._lock = threading.Lock()
        self._frame: Optional[Frame] = None
        self._error: Optional[BaseException] = None
        self._ended = False
        self._stop = threading.Event()
        self._first = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self._count = 0

    def start(self, first_frame_timeout_s: float) -> None:
        self._thread = threading.Thread(target=self._run, name=f"camera-{self.name}", daemon=True)
        self._thread.start()
        if not self._first.wait(first_frame_timeout_s):
            self.stop()
            raise DeviceError(f"camera '{self.name}' delivered no frame within {first_frame_timeout_s:g} s")
        if self._error is not None:
            err = self._error
            self.stop()
            raise err if isinstance(err, DeviceError) else DeviceError(f"camera '{self.name}': {err}")

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                image = self._grab()
            except EndOfStream:
                self._ended = True
                self._first.set()
                return
            except BaseException as exc:  # noqa: BLE001 - surfaced by read()
                self._error = exc
                self._first.set()
                return
            t = self._clock()  # stamped when the frame reached us: the exposure ended just before
            with self._lock:
                self._frame = Frame(t=t, image=image, camera=self.name, index=self._count)
                self._count += 1
            self._first.set()

    def read(self) -> Frame:
        if self._error is not None:
            err = self._error
            raise err if isinstance(err, DeviceError) else DeviceError(f"camera '{self.name}' failed: {err}")
        with self._lock:
            frame = self._frame
        if frame is None:
            raise DeviceError(f"camera '{self.name}' is not connected or has no frame yet")
        if not self._ended:
            age = self._clock() - frame.t
            if age > self._stale_after_s:
                raise DeviceError(
                    f"camera '{self.name}' stopped delivering frames {age:.1f} s ago (unplugged, or another "
                    "program took the device?)")
        return frame

    @property
    def frames_captured(self) -> int:
        return self._count

    @property
    def ended(self) -> bool:
        return self._ended

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=3.0)
        self._thread = None


class GrabbedCamera(Camera):
    """A camera whose frames come from a `LatestFrame` thread (`self._grabber`, None while disconnected):
    `read()` hands out the newest frame and `_stop_grabber()` ends the thread."""

    _grabber: Optional[LatestFrame] = None

    def read(self) -> Frame:
        if self._grabber is None:
            raise DeviceError(f"camera '{self.config.name}' is not connected; call connect() first")
        return self._grabber.read()

    def _stop_grabber(self) -> None:
        if self._grabber is not None:
            self._grabber.stop()
            self._grabber = None
