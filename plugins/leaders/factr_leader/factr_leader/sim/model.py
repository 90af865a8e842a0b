"""Builds the simulated leader's MuJoCo model from the same URDF pinocchio reads, so both see one set of masses
and inertias; adds what a URDF cannot say: servo friction, reflected rotor inertia, torque actuators at the
servo limits, and an end-effector site for the operator's hand."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from factr_api.errors import ConfigError
from factr_leader.per_joint import per_joint
from factr_leader.sim_config import SimLeaderConfig

EE_SITE = "factr_ee"


@dataclass
class SimIndices:
    qpos: np.ndarray  # arm joint qpos addresses, follower order
    dof: np.ndarray  # arm joint dof addresses
    actuators: np.ndarray  # arm actuator ids
    trigger_qpos: int | None
    trigger_dof: int | None
    trigger_actuator: int | None
    ee_site: int


def build_model(cfg: SimLeaderConfig, urdf_path, arm_joints: list[str], torque_limits: np.ndarray,
                gripper_joint: str | None, ee_frame: str, trigger_limit: float) -> tuple[mujoco.MjModel, SimIndices]:
    spec = mujoco.MjSpec.from_file(str(urdf_path))
    spec.compiler.fusestatic = False  # keep the end-effector frame a body, to hang the hand's site on it
    spec.option.timestep = cfg.timestep_s
    # implicitfast integrates joint damping implicitly: the servo's viscous friction stays stable at any step.
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # The leader's PLA links touch nothing in this model; contacts would only cost time.
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    if not cfg.gravity:
        spec.option.gravity = [0.0, 0.0, 0.0]
    dof = len(arm_joints)
    damping = per_joint(cfg.joint_damping, dof, "joint_damping")
    friction = per_joint(cfg.joint_friction, dof, "joint_friction")
    armature = per_joint(cfg.armature, dof, "armature")
    for i, name in enumerate(arm_joints):
        joint = spec.joint(name)
        joint.damping = [float(damping[i]), 0.0, 0.0]  # linear viscous term only
        joint.frictionloss = float(friction[i])
        joint.armature = float(armature[i])
        act = spec.add_actuator()
        act.name = f"servo_{name}"
        act.target = name
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.gainprm[0] = 1.0
        act.ctrllimited = 1
        act.ctrlrange = [-float(torque_limits[i]), float(torque_limits[i])]
    if gripper_joint is not None:
        trig = spec.joint(gripper_joint)
        trig.damping = [0.002, 0.0, 0.0]
        trig.armature = float(armature.min())
        act = spec.add_actuator()
        act.name = "servo_trigger"
        act.target = gripper_joint
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.gainprm[0] = 1.0
        act.ctrllimited = 1
        act.ctrlrange = [-trigger_limit, trigger_limit]
    ee_body = spec.body(ee_frame)
    if ee_body is None:
        raise ConfigError("ee_frame", f"the URDF has no link named '{ee_frame}' for the end effector")
    site = ee_body.add_site()
    site.name = EE_SITE
    model = spec.compile()
    jid = [model.joint(n).id for n in arm_joints]
    idx = SimIndices(
        qpos=np.array([model.jnt_qposadr[j] for j in jid]),
        dof=np.array([model.jnt_dofadr[j] for j in jid]),
        actuators=np.array([model.actuator(f"servo_{n}").id for n in arm_joints]),
        trigger_qpos=None, trigger_dof=None, trigger_actuator=None,
        ee_site=model.site(EE_SITE).id,
    )
    if gripper_joint is not None:
        t = model.joint(gripper_joint).id
        idx.trigger_qpos = int(model.jnt_qposadr[t])
        idx.trigger_dof = int(model.jnt_dofadr[t])
        idx.trigger_actuator = model.actuator("servo_trigger").id
    return model, idx
