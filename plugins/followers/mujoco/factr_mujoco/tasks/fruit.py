"""fruit_pick_place (one arm, gripper): grasp a delicate fruit with limited force and put it into a bowl.

The fruit is a rigid body with a soft contact (a compliant skin, `solref` 0.01 s), not a MuJoCo flex: what the
task measures is the grip force, which must stay below `max_grip_force` (20 N) for the whole episode or the
fruit counts as bruised. Success: the fruit rests inside the bowl (within its inner radius, below its rim), the
arm does not touch it, it is still, for 0.5 s, and it was never squeezed harder than the limit.
Fruits are spheres: MuJoCo gives an ellipsoid a single contact point against a box, which makes pinch grasps
unstable, so the task accepts only spheres.
"""

from __future__ import annotations

import numpy as np

from factr_api.types import ObjectVariant
from factr_mujoco.configs import FruitPickPlaceConfig
from factr_mujoco.scene import ENV_CONAFFINITY, ENV_CONTYPE
from factr_mujoco.tasks.base import SimTask
from factr_mujoco.tasks.objects import OBJECT, object_speed

BOWL_RADIUS = 0.09  # m, inner radius
BOWL_RIM = 0.045  # m, wall height
BOWL_WALLS = 12


class FruitPickPlaceTask(SimTask):
    type_name = "fruit_pick_place"
    Config = FruitPickPlaceConfig
    arms = 1
    needs_gripper = True
    max_duration_s = 15.0
    TRAIN = [
        ObjectVariant("apple", "sphere", (0.029,), (0.75, 0.1, 0.1, 1.0), mass=0.12, friction=0.9),
        ObjectVariant("apricot", "sphere", (0.025,), (0.98, 0.6, 0.2, 1.0), mass=0.06, friction=0.8),
    ]
    TEST = [
        ObjectVariant("orange", "sphere", (0.031,), (0.95, 0.55, 0.1, 1.0), mass=0.15, friction=0.8,
                      texture="noise"),
        ObjectVariant("tomato", "sphere", (0.026,), (0.9, 0.15, 0.1, 1.0), mass=0.08, friction=0.8),
        ObjectVariant("lime", "sphere", (0.024,), (0.4, 0.8, 0.2, 1.0), mass=0.07, friction=0.7),
        ObjectVariant("peach", "sphere", (0.03,), (0.98, 0.7, 0.55, 1.0), mass=0.12, friction=0.6,
                      texture="gradient"),
    ]

    def __init__(self, config: FruitPickPlaceConfig):
        super().__init__(config)
        self.peak_grip = 0.0

    def add_fixtures(self, spec) -> None:
        bowl = spec.worldbody.add_body(name="bowl", pos=[self.config.bowl_x, self.config.bowl_y, 0.0])
        common = dict(rgba=[0.85, 0.85, 0.9, 1.0], contype=ENV_CONTYPE, conaffinity=ENV_CONAFFINITY)
        bowl.add_geom(name="bowl_bottom", type=5, size=[BOWL_RADIUS + 0.01, 0.004, 0], pos=[0, 0, 0.004], **common)
        for k in range(BOWL_WALLS):
            a = 2 * np.pi * k / BOWL_WALLS
            half_len = (BOWL_RADIUS + 0.01) * np.tan(np.pi / BOWL_WALLS) + 0.002
            bowl.add_geom(type=6, size=[0.005, half_len, BOWL_RIM / 2],
                          pos=[(BOWL_RADIUS + 0.005) * np.cos(a), (BOWL_RADIUS + 0.005) * np.sin(a), BOWL_RIM / 2],
                          quat=[np.cos(a / 2), 0, 0, np.sin(a / 2)], **common)

    def add_to_scene(self, spec, variant) -> None:
        super().add_to_scene(spec, variant)
        spec.geom("object_geom").solref = [0.01, 1.0]  # a compliant skin

    def arm_start_q(self, index: int, arm: str):
        return None

    def place(self, world, rng: np.random.Generator, variant: ObjectVariant) -> None:
        k = self.config.placement_noise
        x = self.config.fruit_x + k * rng.uniform(-0.03, 0.03)
        y = self.config.fruit_y + k * rng.uniform(-0.03, 0.03)
        world.set_object_pose([x, y, self.half_height(variant) + 1e-4], [1.0, 0.0, 0.0, 0.0])
        self.peak_grip = 0.0

    @staticmethod
    def half_height(variant: ObjectVariant) -> float:
        return variant.size[0]

    @staticmethod
    def half_width(variant: ObjectVariant) -> float:
        return variant.size[0]

    def update(self, world, t: float) -> None:
        self.peak_grip = max(self.peak_grip, world.contact_force_between(OBJECT, world.arm(0)))
        super().update(world, t)

    def bruised(self) -> bool:
        return self.peak_grip > self.config.max_grip_force

    def in_bowl(self, world) -> bool:
        pos, _ = world.object_pose()
        r = self.half_width(self.variant)
        off = np.hypot(pos[0] - self.config.bowl_x, pos[1] - self.config.bowl_y)
        return off < BOWL_RADIUS - 0.5 * r and pos[2] < BOWL_RIM + self.half_height(self.variant)

    def _success_now(self, world) -> bool:
        if self.bruised() or not self.in_bowl(world):
            return False
        lin, ang = object_speed(world)
        return lin < 0.02 and world.contact_force_between(OBJECT, world.arm(0)) < 1e-6

    def success(self, world) -> bool:
        return self._success and not self.bruised()

    def perturb(self, world, rng: np.random.Generator) -> None:
        """Knock the fruit out of the bowl (or hand) back to a fresh spot on the table."""
        self.place(world, rng, self.variant)
        self._held_since = None
        self._success = False

    def expert(self):
        from factr_mujoco.tasks.fruit_expert import FruitExpert

        return FruitExpert(self)
