"""Config classes of the MuJoCo plugins. Imports only pydantic, so `factr plugins` stays cheap."""

from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field, field_validator, model_validator

from factr_api.config import PluginConfig
from factr_api.config.base import FactrModel

ARM_NAMES = ("panda", "iiwa14")


class TauExtSensorConfig(FactrModel):
    """Sensor model laid over the true contact torque (defaults close to a Franka's estimate)."""

    bias_std: float = Field(0.2, ge=0, description="std of the per-episode offset per joint, N·m")
    bias: Optional[list[float]] = Field(None, description="fixed offset per joint (N·m); overrides bias_std")
    noise_std: float = Field(0.05, ge=0, description="white noise std per joint per control tick, N·m")
    lowpass_hz: float = Field(50.0, ge=0, description="first-order low-pass cut-off, Hz (0 = off)")


class MujocoFollowerConfig(PluginConfig):
    type: Literal["mujoco"] = "mujoco"
    arm: Literal["panda", "iiwa14"] = Field("panda", description="arm model")
    physics_dt: float = Field(0.002, ge=0.001, le=0.002, description="physics step, s (1-2 ms)")
    control_hz: float = Field(500.0, ge=500.0, description="joint-impedance control rate, Hz (>= 500)")
    stiffness: Optional[list[float]] = Field(None, description="joint stiffness N·m/rad; default the arm's")
    damping: Optional[list[float]] = Field(None, description="joint damping N·m·s/rad; default the arm's")
    initial_q: Optional[list[float]] = Field(None, description="start posture, rad; default the arm's home")
    gripper_force: Optional[float] = Field(None, gt=0, description="max force per finger, N")
    gripper_amps_per_newton: float = Field(0.02, gt=0, description="present current per N of finger effort")
    tau_ext: TauExtSensorConfig = Field(default_factory=TauExtSensorConfig)

    per_joint_fields = ("stiffness", "damping", "initial_q")

    def declared_dof(self) -> int:
        return 7

    @model_validator(mode="after")
    def _lengths(self):
        for name in self.per_joint_fields:
            value = getattr(self, name)
            if value is not None and len(value) != 7:
                raise ValueError(f"{name} needs 7 values (one per joint), got {len(value)}")
        if self.tau_ext.bias is not None and len(self.tau_ext.bias) != 7:
            raise ValueError(f"tau_ext.bias needs 7 values, got {len(self.tau_ext.bias)}")
        for name in ("stiffness", "damping"):
            value = getattr(self, name)
            if value is not None and min(value) < 0:
                raise ValueError(f"{name} must be >= 0")
        return self


class MujocoCameraConfig(PluginConfig):
    type: Literal["mujoco"] = "mujoco"
    name: str = Field("front", description="a camera of the scene: front, top, side, wrist (one arm), "
                                           "wrist_left / wrist_right (two arms)")
    width: int = Field(128, ge=32, le=640, description="pixels (96-224 typical)")
    height: int = Field(128, ge=32, le=640, description="pixels (96-224 typical)")


SHAPES = ("box", "cylinder", "sphere", "capsule", "ellipsoid")
TEXTURES = ("checker", "gradient", "noise")
# number of size values each shape takes (MuJoCo half-size convention)
SHAPE_SIZES = {"box": 3, "cylinder": 2, "sphere": 1, "capsule": 2, "ellipsoid": 3}


class ObjectVariantConfig(FactrModel):
    """An object defined in YAML: appearance, geometry, physics (see factr_api.types.ObjectVariant)."""

    name: str
    shape: Literal["box", "cylinder", "sphere", "capsule", "ellipsoid"] = "box"
    size: list[float] = Field(..., description="half-sizes in m, MuJoCo's convention for the shape")
    rgba: list[float] = Field([0.8, 0.3, 0.2, 1.0], min_length=4, max_length=4)
    texture: Optional[Literal["checker", "gradient", "noise"]] = None
    mass: float = Field(0.2, gt=0, description="kg")
    friction: float = Field(0.8, gt=0, description="sliding friction coefficient")

    @field_validator("size")
    @classmethod
    def _positive(cls, v):
        if any(s <= 0 for s in v):
            raise ValueError(f"every size must be > 0 m (half-sizes), got {v}")
        return v

    @field_validator("rgba")
    @classmethod
    def _unit(cls, v):
        if any(c < 0 or c > 1 for c in v):
            raise ValueError(f"rgba values must lie in 0..1, got {v}")
        return v

    @model_validator(mode="after")
    def _size_count(self):
        need = SHAPE_SIZES[self.shape]
        if len(self.size) != need:
            raise ValueError(f"size: a {self.shape} takes {need} half-size value(s), got {len(self.size)}")
        return self

    def to_variant(self):
        from factr_api.types import ObjectVariant

        return ObjectVariant(name=self.name, shape=self.shape, size=tuple(self.size), rgba=tuple(self.rgba),
                             mass=self.mass, friction=self.friction, texture=self.texture)


class SimTaskConfig(PluginConfig):
    """Fields every MuJoCo task shares."""

    objects: dict[str, list[ObjectVariantConfig]] = Field(
        default_factory=dict,
        description="extra object sets by name (a set named train/test replaces the shipped one)",
    )
    placement_noise: float = Field(1.0, ge=0, le=2.0, description="scale of the seeded placement randomisation")


class PivotConfig(SimTaskConfig):
    type: Literal["pivot"] = "pivot"
    object_x: float = Field(0.47, description="nominal x (m, in front of the arm base) of the object's centre")
    object_y: float = Field(0.0, description="nominal y (m) of the object's centre")
    wall_x: float = Field(0.62, description="x (m) of the fixture face the object is pivoted against")


class BoxLiftConfig(SimTaskConfig):
    type: Literal["box_lift"] = "box_lift"
    object_x: float = Field(0.5, description="nominal x (m) of the box centre")
    object_y: float = Field(0.0, description="nominal y (m) of the box centre")
    lift_height: float = Field(0.05, gt=0, description="m the box bottom must clear the table to count")
    hold_s: float = Field(2.0, gt=0, description="s the box must stay lifted")
