"""Datasheet figures of the Dynamixel servos the FACTR leader is built from (ROBOTIS e-Manual).

Torque limits are the stall torques at the 12 V supply the leader runs on; they are what a servo can hold, so the
leader's torque limits (and `K_fp`, the leader/follower torque ratio) come from here. Dimensions are the case
(W x H x D) and are used only to give the URDF servo bodies a plausible inertia.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

OPERATING_VOLTAGE_V = 12.0


@dataclass(frozen=True)
class ServoSpec:
    model: str
    stall_torque_nm: float  # at OPERATING_VOLTAGE_V
    stall_current_a: float  # at OPERATING_VOLTAGE_V
    no_load_speed_rpm: float  # at OPERATING_VOLTAGE_V
    mass_kg: float
    case_mm: tuple[float, float, float]  # W x H x D
    gear_ratio: float

    @property
    def no_load_speed_rad_s(self) -> float:
        return self.no_load_speed_rpm * 2.0 * math.pi / 60.0


XM430_W210_T = ServoSpec(
    model="XM430-W210-T",
    stall_torque_nm=3.0,
    stall_current_a=2.3,
    no_load_speed_rpm=77.0,
    mass_kg=0.082,
    case_mm=(28.5, 46.5, 34.0),
    gear_ratio=212.6,
)

XC330_T288_T = ServoSpec(
    model="XC330-T288-T",
    stall_torque_nm=1.00,
    stall_current_a=0.88,
    no_load_speed_rpm=71.0,
    mass_kg=0.023,
    case_mm=(20.0, 34.0, 26.0),
    gear_ratio=288.35,
)

# The FACTR leader's servo per joint (paper BOM: 2 x XM430-W210-T on joints 2 and 4, 6 x XC330-T288-T on the
# other five arm joints and the gripper trigger).
ARM_SERVOS: tuple[ServoSpec, ...] = (
    XC330_T288_T,
    XM430_W210_T,
    XC330_T288_T,
    XM430_W210_T,
    XC330_T288_T,
    XC330_T288_T,
    XC330_T288_T,
)
TRIGGER_SERVO: ServoSpec = XC330_T288_T
