"""The trip log: every time a guard acts, one entry with when, which arm, which guard and why.

Guards that stay active for a while (saturation, a stale stream) are logged on onset, with the number of ticks
they stayed active kept in `active_ticks`, so a 10 s saturation is one readable line, not 5000.
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass
from typing import Callable, Optional

logger = logging.getLogger("factr.safety")

# Guards that limit normal operation (a fast hand, a hard push, arms close together): logged at INFO so a long
# session is not a wall of warnings; every other guard is a fault and logged as a WARNING.
LIMIT_GUARDS = frozenset({"velocity_clamp", "torque_saturated", "joint_limit", "collision_filter"})


@dataclass(frozen=True)
class Trip:
    t: float  # session time, s
    arm: str
    guard: str  # e.g. "nonfinite_torque", "stale_follower", "leader_jump", "estop"
    detail: str


class TripLog:
    def __init__(self, on_trip: Optional[Callable[[Trip], None]] = None):
        self.trips: list[Trip] = []
        self.active_ticks: dict[tuple[str, str], int] = {}
        self._active: set[tuple[str, str]] = set()
        self._on_trip = on_trip

    def trip(self, t: float, arm: str, guard: str, detail: str) -> Trip:
        event = Trip(t, arm, guard, detail)
        self.trips.append(event)
        level = logging.INFO if guard in LIMIT_GUARDS else logging.WARNING
        logger.log(level, "safety %s [%s] at t=%.3fs: %s", guard, arm, t, detail)
        if self._on_trip is not None:
            self._on_trip(event)
        return event

    def condition(self, active: bool, t: float, arm: str, guard: str, detail: Callable[[], str]) -> bool:
        """Edge-triggered guard: log when `active` becomes true, count ticks while it stays true."""
        key = (arm, guard)
        if active:
            self.active_ticks[key] = self.active_ticks.get(key, 0) + 1
            if key not in self._active:
                self._active.add(key)
                self.trip(t, arm, guard, detail())
        else:
            self._active.discard(key)
        return active

    def is_active(self, arm: str, guard: str) -> bool:
        return (arm, guard) in self._active

    def guards(self) -> set[str]:
        return {t.guard for t in self.trips}

    def grouped(self) -> list[dict]:
        """One row per (arm, guard): how often it tripped, ticks active, the first time and reason."""
        rows: dict[tuple[str, str], dict] = {}
        for trip in self.trips:
            row = rows.setdefault((trip.arm, trip.guard), {"arm": trip.arm, "guard": trip.guard, "count": 0,
                                                           "first_t": trip.t, "detail": trip.detail})
            row["count"] += 1
        for key, row in rows.items():
            row["active_ticks"] = self.active_ticks.get(key, 0)
            row["fault"] = row["guard"] not in LIMIT_GUARDS
        return list(rows.values())

    def summary(self) -> dict:
        return {
            "trips": [asdict(t) for t in self.trips],
            "active_ticks": {f"{arm}/{guard}": n for (arm, guard), n in sorted(self.active_ticks.items())},
        }
