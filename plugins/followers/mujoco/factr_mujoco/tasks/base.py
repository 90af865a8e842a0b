"""What the MuJoCo tasks share: object sets (shipped + YAML), the object in the scene, seeded resets."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from factr_api.errors import ConfigError
from factr_api.interfaces import Task
from factr_api.types import ObjectVariant
from factr_mujoco.tasks.objects import add_object, apply_physics


class SimTask(Task):
    """Subclasses set `TRAIN`/`TEST` (shipped variants; the config class says which shapes fit), and
    implement `add_fixtures(spec)`, `place(world, rng, variant)`, `_success_now(world)`."""

    TRAIN: ClassVar[list[ObjectVariant]] = []
    TEST: ClassVar[list[ObjectVariant]] = []
    hold_s: float = 0.5  # the success state must last this long

    def __init__(self, config):
        self.config = config
        self.sets: dict[str, list[ObjectVariant]] = {"train": list(self.TRAIN), "test": list(self.TEST)}
        for name, variants in config.objects.items():  # validated by the config (shape, size, placement)
            self.sets[name] = [v.to_variant() for v in variants]
        self.variant = self.default_variant()
        self._held_since = None
        self._success = False

    def object_set(self, name: str) -> list[ObjectVariant]:
        if name not in self.sets:
            raise ConfigError("eval.object_sets", f"task '{self.type_name}' has no object set '{name}'. "
                                                  f"Sets: {', '.join(self.sets)} (more can be defined under task.objects)")
        return list(self.sets[name])

    def default_variant(self) -> ObjectVariant:
        return self.sets["train"][0]

    # -- scene -----------------------------------------------------------------------------------------------
    def add_to_scene(self, spec, variant) -> None:
        self.add_fixtures(spec)
        add_object(spec, variant or self.default_variant(), pos=(0.5, 0.0, 0.3))

    def add_fixtures(self, spec) -> None:
        """Walls and other static pieces. Default: none."""

    def apply_variant(self, world, variant) -> None:
        apply_physics(world, variant)

    # -- episodes --------------------------------------------------------------------------------------------
    def reset(self, world, rng: np.random.Generator, variant: ObjectVariant) -> None:
        world.prepare(variant)
        world.reset_state(int(rng.integers(0, 2**31 - 1)))
        self.place(world, rng, variant)
        self.variant = variant
        self._held_since = None
        self._success = False

    def update(self, world, t: float) -> None:
        """Hold timer: success once `_success_now` has held for `hold_s` of simulated time."""
        if self._success_now(world):
            if self._held_since is None:
                self._held_since = t
            if t - self._held_since >= self.hold_s - 1e-9:
                self._success = True
        else:
            self._held_since = None

    def success(self, world) -> bool:
        return self._success
