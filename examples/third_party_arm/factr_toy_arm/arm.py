"""A two-joint planar arm simulated in plain Python, with a virtual wall that produces external torque."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from factr_api.config import PluginConfig
from factr_api.interfaces import Follower, Simulated
from factr_api.types import FollowerState, JointCommand


class ToyArmConfig(PluginConfig):
    type: Literal["toy_arm"] = "toy_arm"
    time_constant_s: float = Field(0.02, gt=0, description="first-order tracking lag of each joint")
    wall_angle: float = Field(0.8, description="joint 1 meets a wall at this angle (rad)")
    wall_stiffness: float = Field(50.0, ge=0, description="N·m/rad pushed back by the wall")
    initial_q: list[float] = Field([0.0, 0.0], min_length=2, max_length=2)

    def declared_dof(self) -> int:
        return 2


class ToyArm(Follower, Simulated):
    type_name = "toy_arm"
    Config = ToyArmConfig

    def __init__(self, config: ToyArmConfig):
        self.config = config
        self._q = np.array(config.initial_q, dtype=float)
        self._dq = np.zeros(2)
        self._target = self._q.copy()
        self._t = 0.0
        self._connected = False

    @property
    def dof(self) -> int:
        return 2

    @property
    def joint_lower(self) -> np.ndarray:
        return np.array([-2.5, -2.5])

    @property
    def joint_upper(self) -> np.ndarray:
        return np.array([2.5, 2.5])

    @property
    def velocity_limits(self) -> np.ndarray:
        return np.array([2.0, 2.0])

    @property
    def torque_limits(self) -> np.ndarray:
        return np.array([20.0, 20.0])

    def connect(self) -> None:
        self._connected = True

    def _wall_torque(self) -> np.ndarray:
        penetration = max(0.0, self._q[0] - self.config.wall_angle)
        return np.array([-self.config.wall_stiffness * penetration, 0.0])

    def read(self) -> FollowerState:
        return FollowerState(t=self._t, q=self._q.copy(), dq=self._dq.copy(), tau_ext=self._wall_torque())

    def _command_impl(self, command: JointCommand) -> None:
        self._target = command.q.copy()

    def hold(self) -> None:
        self._target = self._q.copy()

    @property
    def sim_time(self) -> float:
        return self._t

    def advance(self, dt: float) -> None:
        # The wall is stiff compared with the position loop: the arm settles where the servo's pull
        # (proportional to the tracking error, servo stiffness 100 N·m/rad) balances the wall.
        servo_stiffness = 100.0
        effective_target = self._target.copy()
        pen_target = effective_target[0] - self.config.wall_angle
        if pen_target > 0:
            k = self.config.wall_stiffness
            effective_target[0] = self.config.wall_angle + pen_target * servo_stiffness / (servo_stiffness + k)
        velocity = (effective_target - self._q) / self.config.time_constant_s
        velocity = np.clip(velocity, -self.velocity_limits, self.velocity_limits)
        self._q = self._q + velocity * dt
        self._dq = velocity
        self._t += dt
