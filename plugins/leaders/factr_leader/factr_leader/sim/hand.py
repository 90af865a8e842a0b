"""The simulated operator's hand: where it wants the leader to be, and the spring-damper force it applies.

It is evaluated every physics step (a hand is a continuous-time thing), on the leader's current MuJoCo state.
"""

from __future__ import annotations

from typing import Optional

import mujoco
import numpy as np

from factr_leader.per_joint import per_joint
from factr_leader.sim.model import SimIndices
from factr_leader.sim_config import OperatorHandConfig


class OperatorHand:
    def __init__(self, cfg: OperatorHandConfig, model: mujoco.MjModel, idx: SimIndices, dof: int):
        self.cfg = cfg
        self.model = model
        self.idx = idx
        self.mode = cfg.mode
        self.k = per_joint(cfg.stiffness, dof, "hand.stiffness")
        self.d = per_joint(cfg.damping, dof, "hand.damping")
        self.q_target: Optional[np.ndarray] = None
        self.trigger_target: Optional[float] = None
        self._target_data = mujoco.MjData(model)  # forward kinematics of the target posture (cartesian mode)
        self.p_target = np.zeros(3)
        self.R_target = np.eye(3)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._quat = np.zeros(4)
        self._quat_t = np.zeros(4)
        self._rotvec = np.zeros(3)
        self.torque = np.zeros(dof)  # N·m the hand applied on the arm joints, last physics step
        self.wrench = np.zeros(6)  # cartesian mode: force (N) and moment (N·m) at the EE, world frame
        self.trigger_torque = 0.0
        self.push = np.zeros(dof)  # a constant joint torque the operator adds on top of the spring (N·m)

    def set_target(self, q: np.ndarray, trigger_angle: Optional[float]) -> None:
        self.q_target = q.copy()
        if trigger_angle is not None:
            self.trigger_target = float(trigger_angle)
        if self.mode == "cartesian":
            td = self._target_data
            td.qpos[self.idx.qpos] = q
            mujoco.mj_kinematics(self.model, td)
            self.p_target[:] = td.site_xpos[self.idx.ee_site]
            self.R_target[:] = td.site_xmat[self.idx.ee_site].reshape(3, 3)
            mujoco.mju_mat2Quat(self._quat_t, td.site_xmat[self.idx.ee_site])

    def apply(self, data: mujoco.MjData) -> None:
        """Write the hand's joint torque into data.qfrc_applied (kinematics of `data` must be current)."""
        idx = self.idx
        data.qfrc_applied[:] = 0.0
        self.torque[:] = 0.0
        self.wrench[:] = 0.0
        self.trigger_torque = 0.0
        if self.mode != "off" and self.q_target is not None:
            if self.mode == "joint":
                q = data.qpos[idx.qpos]
                dq = data.qvel[idx.dof]
                self.torque[:] = self.k * (self.q_target - q) - self.d * dq
            else:
                self._cartesian(data)
        self.torque += self.push
        data.qfrc_applied[idx.dof] = self.torque
        if idx.trigger_dof is not None and self.trigger_target is not None:
            c = self.cfg
            self.trigger_torque = (c.trigger_stiffness * (self.trigger_target - data.qpos[idx.trigger_qpos])
                                   - c.trigger_damping * data.qvel[idx.trigger_dof])
            data.qfrc_applied[idx.trigger_dof] = self.trigger_torque

    def _cartesian(self, data: mujoco.MjData) -> None:
        c, idx = self.cfg, self.idx
        mujoco.mj_jacSite(self.model, data, self._jacp, self._jacr, idx.ee_site)
        jp = self._jacp[:, idx.dof]
        jr = self._jacr[:, idx.dof]
        dq = data.qvel[idx.dof]
        p = data.site_xpos[idx.ee_site]
        mujoco.mju_mat2Quat(self._quat, data.site_xmat[idx.ee_site])
        mujoco.mju_subQuat(self._rotvec, self._quat_t, self._quat)  # rotation from current to target, body frame
        R = data.site_xmat[idx.ee_site].reshape(3, 3)
        rot_err = R @ self._rotvec
        force = c.translational_stiffness * (self.p_target - p) - c.translational_damping * (jp @ dq)
        moment = c.rotational_stiffness * rot_err - c.rotational_damping * (jr @ dq)
        self.wrench[:3] = force
        self.wrench[3:] = moment
        self.torque[:] = jp.T @ force + jr.T @ moment
