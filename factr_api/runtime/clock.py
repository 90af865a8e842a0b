"""Session clocks. `now()` is the session time in s that devices stamp their readings with.

- `SimClock`: lockstep simulated time; a tick takes as long as its computation (faster than real time) and the
  session is deterministic. The runtime advances every simulated world by `dt` at the end of each tick.
- `WallClock`: real time for hardware; `wait_next()` sleeps until the next tick, spinning for the last stretch
  because `time.sleep` alone overshoots by ~50-100 µs, a tenth of a 1 kHz period.
"""

from __future__ import annotations

import time


class SimClock:
    simulated = True

    def __init__(self, dt: float, start: float = 0.0):
        self.dt = dt
        self._t = start

    def now(self) -> float:
        return self._t

    def set(self, t: float) -> None:
        self._t = t

    def wait_next(self) -> None:
        self._t += self.dt


class WallClock:
    simulated = False
    SPIN_S = 0.0003  # the last 300 µs before a deadline are spun, not slept

    def __init__(self, dt: float):
        self.dt = dt
        self._t0 = time.perf_counter()
        self._next = self._t0 + dt

    def now(self) -> float:
        return time.perf_counter() - self._t0

    def wait_next(self) -> None:
        remaining = self._next - time.perf_counter()
        if remaining > self.SPIN_S:
            time.sleep(remaining - self.SPIN_S)
        while time.perf_counter() < self._next:
            pass
        self._next += self.dt
        late = time.perf_counter() - self._next
        if late > self.dt:  # more than a whole tick behind: skip missed slots instead of bursting to catch up
            self._next += (late // self.dt) * self.dt
