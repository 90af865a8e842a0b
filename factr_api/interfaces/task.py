"""Simulated tasks: a scene addition, seeded resets with an object variant, success, a scripted expert."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar, Optional

import numpy as np

from factr_api.interfaces.base import Plugin
from factr_api.types import ObjectVariant


class ScriptedExpert(ABC):
    """Privileged-state expert that stands in for the human operator in simulation."""

    @abstractmethod
    def reset(self, world: Any) -> None: ...

    @abstractmethod
    def action(self, world: Any, t: float) -> tuple[np.ndarray, Optional[np.ndarray]]:
        """Joint targets (rad, all arms concatenated) and gripper targets (0..1 per arm, or None) at time t."""


class Task(Plugin, ABC):
    """A contact-rich task in a simulated world.

    - `arms`: how many follower arms it needs (1 or 2); `needs_gripper`.
    - `object_set(name)`: the shipped variants, ``"train"`` and ``"test"`` at least; configs may define more.
    - `reset(world, rng, variant)`: place the object (seeded) and the arms; deterministic for a given seed.
    - `success(world)`: the paper's criterion, evaluated on the current state (some tasks keep a hold timer,
      hence `update(world, t)` each control tick).
    - `perturb(world)`: knock the object down (the paper's recovery test).
    - `max_duration_s`: the episode time limit.
    """

    arms: ClassVar[int] = 1
    needs_gripper: ClassVar[bool] = False
    max_duration_s: ClassVar[float] = 20.0

    @abstractmethod
    def object_set(self, name: str) -> list[ObjectVariant]: ...

    @abstractmethod
    def reset(self, world: Any, rng: np.random.Generator, variant: ObjectVariant) -> None: ...

    def update(self, world: Any, t: float) -> None:
        """Advance success bookkeeping (hold timers). Default: nothing."""

    @abstractmethod
    def success(self, world: Any) -> bool: ...

    @abstractmethod
    def perturb(self, world: Any, rng: np.random.Generator) -> None: ...

    @abstractmethod
    def expert(self) -> ScriptedExpert: ...
