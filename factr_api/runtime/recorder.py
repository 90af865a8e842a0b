"""Taking dataset frames at the dataset rate from a running haptic loop, without ever blocking it.

- `LockstepRecorder` (sim clock): a session observer that captures a frame whenever simulated time crosses the
  next frame time; deterministic, and the session is paused while it renders, so nothing is late.
- `ThreadedRecorder` (wall clock): the observer only swaps in a snapshot of the latest tick (a few µs); a
  recording thread wakes at the dataset rate, reads the cameras, and hands frames and episode commits to the
  `DatasetWriter` — PNG encoding and disk writes happen there, never on the haptic thread.
"""

from __future__ import annotations

import dataclasses
import queue
import threading
import time
from typing import Optional

from factr_api.runtime.frames import frame_values


def _images(rig) -> dict:
    return {cam.name: cam.read().image for cam in rig.cameras}


class LockstepRecorder:
    def __init__(self, writer, rig, fps: float):
        self.writer, self.rig, self.fps = writer, rig, fps
        self._next_t: Optional[float] = None
        self.frames_written = 0

    def begin(self, t0: float, task: str = "") -> None:
        self.writer.begin_episode(task)
        self._next_t = t0
        self._t0 = t0

    def __call__(self, session) -> None:
        if self._next_t is None:
            return
        t = session.now()
        if t + 1e-9 >= self._next_t:
            values = frame_values(self.rig, session.arm_ticks, _images(self.rig))
            self.writer.add_frame(values, timestamp=round((t - self._t0) * self.fps) / self.fps)
            self.frames_written += 1
            self._next_t += 1.0 / self.fps

    def end(self, keep: bool = True, **extras) -> Optional[int]:
        self._next_t = None
        if not keep:
            self.writer.discard_episode()
            return None
        return self.writer.end_episode(**extras)

    def close(self) -> None:
        self._next_t = None
        self.writer.close()


class ThreadedRecorder:
    def __init__(self, writer, rig, fps: float):
        self.writer, self.rig, self.fps = writer, rig, fps
        self._latest = None  # (session time, [ArmTick copies]); replaced whole, so reads never see half a tick
        self._commands: "queue.Queue[tuple]" = queue.Queue()
        self._capturing = False
        self._stop = threading.Event()
        self.error: Optional[BaseException] = None
        self.frames_written = 0
        self.capture_ms: list[float] = []
        self._thread = threading.Thread(target=self._loop, name="factr-recorder", daemon=True)
        self._thread.start()

    def __call__(self, session) -> None:
        self._latest = (session.now(), [dataclasses.replace(t) for t in session.arm_ticks])

    def begin(self, t0: float = 0.0, task: str = "") -> None:
        self._commands.put(("begin", task, None))

    def end(self, keep: bool = True, **extras):
        """Queue the commit (or discard) and return an Event-like handle; `result` holds the episode index."""
        done = _Pending()
        self._commands.put(("end" if keep else "discard", extras, done))
        return done

    def _loop(self) -> None:
        period = 1.0 / self.fps
        next_t = time.perf_counter()
        while not self._stop.is_set():
            done = None
            try:
                while True:
                    kind, arg, done = self._commands.get_nowait()
                    if kind == "begin":
                        self.writer.begin_episode(arg)
                        self._capturing = True
                    else:
                        self._capturing = False
                        result = self.writer.end_episode(**arg) if kind == "end" else self.writer.discard_episode()
                        done.set(result)
            except queue.Empty:
                pass
            except BaseException as exc:  # surfaced to the session on the main thread
                self.error = exc
                if done is not None:
                    done.set(None)
                self._capturing = False
            latest = self._latest
            if self._capturing and latest is not None:
                start = time.perf_counter()
                _, ticks = latest
                try:
                    # timestamp = frame_index / fps, LeRobot's convention (its loader checks the grid); the
                    # thread wakes on that grid, so capture times sit on it up to the scheduling jitter.
                    self.writer.add_frame(frame_values(self.rig, ticks, _images(self.rig)))
                    self.frames_written += 1
                except BaseException as exc:
                    self.error, self._capturing = exc, False
                self.capture_ms.append((time.perf_counter() - start) * 1e3)
            next_t += period
            delay = next_t - time.perf_counter()
            if delay > 0:
                self._stop.wait(delay)
            else:
                next_t = time.perf_counter()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.writer.close()


class _Pending:
    def __init__(self):
        self._event = threading.Event()
        self.result = None

    def set(self, result) -> None:
        self.result = result
        self._event.set()

    def wait(self, timeout: Optional[float] = None) -> bool:
        return self._event.wait(timeout)
