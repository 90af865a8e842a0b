"""Haptic loop telemetry: achieved rate, period percentiles, deadline misses and the time spent in each stage.

Samples go into fixed-size ring buffers (the last `window` ticks), so a long session costs constant memory and
recording a tick is a few array stores. A deadline miss is a tick whose work took longer than the period.
"""

from __future__ import annotations

import time
from typing import Optional

import numpy as np


class LoopTelemetry:
    def __init__(self, rate_hz: float, stages: list[str], window: int = 200_000):
        self.rate_hz = rate_hz
        self.period = 1.0 / rate_hz
        self.stages = list(stages)
        self._stage_index = {s: i for i, s in enumerate(self.stages)}
        self.window = window
        self._periods = np.zeros(window)
        self._work = np.zeros(window)
        self._stage_times = np.zeros((window, len(self.stages)))
        self.ticks = 0
        self.deadline_misses = 0
        self._last_start: Optional[float] = None
        self._tick_start = 0.0
        self._mark = 0.0
        self._first_start: Optional[float] = None

    def begin_tick(self) -> None:
        now = time.perf_counter()
        if self._last_start is not None:
            self._periods[self.ticks % self.window] = now - self._last_start
        else:
            self._first_start = now
        self._last_start = now
        self._tick_start = self._mark = now
        self._stage_times[self.ticks % self.window] = 0.0

    def stage(self, name: str) -> None:
        """Close the stage `name`: the time since the previous mark is charged to it."""
        now = time.perf_counter()
        self._stage_times[self.ticks % self.window, self._stage_index[name]] += now - self._mark
        self._mark = now

    def end_tick(self) -> None:
        work = time.perf_counter() - self._tick_start
        self._work[self.ticks % self.window] = work
        if work > self.period:
            self.deadline_misses += 1
        self.ticks += 1

    def summary(self, last: Optional[int] = None) -> dict:
        """Whole-window statistics, or over the `last` ticks only (cheap enough for a live display)."""
        n = min(self.ticks, self.window)
        # Periods are measured between tick starts, so the very first tick has none.
        periods = self._periods[1:n] if self.ticks <= self.window else self._periods[:n]
        if last is not None and n > last:
            idx = (np.arange(self.ticks - last, self.ticks)) % self.window
            periods, n_view = self._periods[idx], idx
        else:
            n_view = None
        elapsed = (self._last_start - self._first_start) if self._first_start is not None else 0.0
        out = {
            "rate_hz_target": self.rate_hz,
            "ticks": self.ticks,
            "achieved_rate_hz": (self.ticks - 1) / elapsed if elapsed > 0 else None,
            "deadline_misses": self.deadline_misses,
            "deadline_miss_fraction": self.deadline_misses / self.ticks if self.ticks else 0.0,
        }
        if len(periods):
            ms = periods * 1e3
            out.update(period_ms_p50=float(np.percentile(ms, 50)), period_ms_p99=float(np.percentile(ms, 99)),
                       period_ms_max=float(ms.max()), period_jitter_ms_std=float(ms.std()))
        if n:
            sel = slice(0, n) if n_view is None else n_view
            work_ms = self._work[sel] * 1e3
            out["work_ms_p50"] = float(np.percentile(work_ms, 50))
            out["work_ms_p99"] = float(np.percentile(work_ms, 99))
            st = self._stage_times[sel] * 1e3
            out["stages_ms"] = {s: {"mean": float(st[:, i].mean()), "p99": float(np.percentile(st[:, i], 99))}
                                for i, s in enumerate(self.stages)}
        return out
