"""Arm models: each builds an MjSpec whose root body is the arm base, plus the numbers the follower needs.

Every arm model provides the same named elements so the scene and the follower treat arms alike:
joints ``joint1..joint7`` (in the arm's own names, listed in `ArmModel.joints`), finger joints, a ``tcp`` site
(tool centre point between the fingertips), a ``flange`` site on the hand body (where a wrist F/T sensor would
sit: the hand and fingers are its load) and a ``wrist`` camera on the hand.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from factr_api.errors import ConfigError


@dataclass(frozen=True)
class ArmModel:
    name: str
    build: Callable  # () -> mujoco.MjSpec with root body `root_body`
    root_body: str
    joints: tuple[str, ...]
    finger_joints: tuple[str, ...]
    hand_body: str
    lower: np.ndarray  # rad
    upper: np.ndarray  # rad
    velocity_limits: np.ndarray  # rad/s
    torque_limits: np.ndarray  # N·m
    stiffness: np.ndarray  # default joint impedance, N·m/rad
    damping: np.ndarray  # N·m·s/rad
    home: np.ndarray  # rad, hand pointing down above the table
    finger_open: float = 0.04  # m, travel of each finger from closed to open
    finger_force: float = 35.0  # N per finger (70 N grasp)
    palm_half: float = 0.031  # m, half-thickness of the hand across its flat sides (tool x), what presses a box
    palm_offset: float = 0.078  # m, from the TCP up (along -tool z) to the middle of those flat sides
    palm_bottom: float = 0.032  # m from the TCP up to the underside of the hand between the fingers
    mount_back: float = 0.0  # m the base stands behind its nominal spot, so the task area suits the arm's reach

    @property
    def dof(self) -> int:
        return len(self.joints)


def arm_model(name: str, path: str = "follower.arm") -> ArmModel:
    """The model named `name`; an unknown name is a ConfigError naming `path` and the choices."""
    from factr_mujoco.arms.iiwa14 import IIWA14
    from factr_mujoco.arms.panda import PANDA

    models = {"panda": PANDA, "iiwa14": IIWA14}
    if name not in models:
        raise ConfigError(path, f"unknown arm '{name}'. Valid arms: {', '.join(sorted(models))}")
    return models[name]
