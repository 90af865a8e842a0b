"""Config classes of the torque sources (pydantic only)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from factr_api.config import PluginConfig


class TauExtConfig(PluginConfig):
    type: Literal["tau_ext"] = "tau_ext"
    lowpass_hz: float = Field(0.0, ge=0, description="extra first-order low-pass on top of the arm's, Hz (0 = off)")


class GripperCurrentConfig(PluginConfig):
    type: Literal["gripper_current"] = "gripper_current"


class WristFTConfig(PluginConfig):
    type: Literal["wrist_ft"] = "wrist_ft"
    force_noise_std: float = Field(0.1, ge=0, description="white noise per axis, N (a 6-axis F/T sensor's)")
    torque_noise_std: float = Field(0.005, ge=0, description="white noise per axis, N·m")
    force_bias: list[float] = Field([0.0, 0.0, 0.0], min_length=3, max_length=3, description="offset, N")
    torque_bias: list[float] = Field([0.0, 0.0, 0.0], min_length=3, max_length=3, description="offset, N·m")
