"""Config of the simulated leader (`type: sim`). Only pydantic here."""

from __future__ import annotations

from typing import Literal, Optional, Union

from pydantic import Field

from factr_api.config import FactrModel, PluginConfig

PerJoint = Union[float, list[float]]

DEFAULT_INITIAL_Q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]


class OperatorHandConfig(FactrModel):
    """The simulated operator's hand: a spring-damper pulling the leader towards the operator target.

    `joint`: one spring per joint (the operator guides every joint). `cartesian`: a 6-D spring at the end
    effector towards the target's end-effector pose (a hand holding the handle; the redundant posture is left to
    the null-space term). `off`: nobody touches the leader.
    """

    mode: Literal["joint", "cartesian", "off"] = "joint"
    stiffness: PerJoint = Field(3.0, description="joint mode: N·m/rad")
    damping: PerJoint = Field(0.08, description="joint mode: N·m·s/rad")
    translational_stiffness: float = Field(300.0, ge=0.0, description="cartesian mode: N/m")
    translational_damping: float = Field(6.0, ge=0.0, description="cartesian mode: N·s/m")
    rotational_stiffness: float = Field(3.0, ge=0.0, description="cartesian mode: N·m/rad")
    rotational_damping: float = Field(0.06, ge=0.0, description="cartesian mode: N·m·s/rad")
    trigger_stiffness: float = Field(0.5, ge=0.0, description="finger on the trigger: N·m/rad")
    trigger_damping: float = Field(0.01, ge=0.0, description="finger on the trigger: N·m·s/rad")


class SimLeaderConfig(PluginConfig):
    """A MuJoCo model of the FACTR leader arm with torque actuators at the servo limits, moved by a simulated
    operator's hand. `mode: kinematic` skips the leader's dynamics: it reads exactly the operator targets (fast
    data collection); torques written to it are recorded but move nothing."""

    type: Literal["sim"] = "sim"
    per_joint_fields = ("initial_q", "joint_damping", "joint_friction", "armature")
    mode: Literal["dynamic", "kinematic"] = "dynamic"
    urdf: Optional[str] = Field(None, description="leader URDF (same joint order as the follower); default: shipped")
    ee_frame: str = Field("ee", description="URDF frame used as the end effector (hand, Jacobian)")
    gripper_joint: Optional[str] = Field("trigger", description="URDF joint of the gripper trigger; null: none")
    initial_q: list[float] = Field(default_factory=lambda: list(DEFAULT_INITIAL_Q), description="rad")
    initial_gripper: float = Field(0.0, ge=0.0, le=1.0)
    timestep_s: float = Field(0.0005, gt=0.0, le=0.005, description="physics step")
    gravity: bool = Field(True, description="simulate gravity (off: a weightless arm, for tests)")
    joint_damping: PerJoint = Field(0.01, description="servo viscous friction, N·m·s/rad")
    joint_friction: PerJoint = Field(0.02, description="servo dry (Coulomb) friction, N·m")
    armature: PerJoint = Field(0.002, description="reflected rotor inertia of the geared servo, kg·m²")
    hand: OperatorHandConfig = OperatorHandConfig()

    def declared_dof(self) -> Optional[int]:
        return len(self.initial_q)

    def check_dof(self, dof: int) -> None:
        super().check_dof(dof)
        for name in ("stiffness", "damping"):
            value = getattr(self.hand, name)
            if isinstance(value, list) and len(value) != dof:
                raise ValueError(f"hand.{name} has {len(value)} values but the arm has {dof} joints")
