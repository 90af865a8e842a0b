"""Joint-impedance control like the real arms' (Franka's joint impedance mode, KUKA FRI's joint impedance):

    tau = K (q_ref - q) - D dq + bias(q, dq)

`bias` is MuJoCo's gravity + Coriolis + centrifugal force at the current state (what the arms' firmware
compensates with their own model). `q_ref` follows the commanded target no faster than the joint velocity
limits, and the total torque is clipped to the torque limits, so a jump in the target never becomes a jump in
torque or speed.
"""

from __future__ import annotations

import numpy as np


class JointImpedance:
    def __init__(self, stiffness, damping, velocity_limits, torque_limits, control_dt: float):
        self.kp = np.asarray(stiffness, dtype=float)
        self.kd = np.asarray(damping, dtype=float)
        self.vmax = np.asarray(velocity_limits, dtype=float)
        self.tmax = np.asarray(torque_limits, dtype=float)
        self.dt = float(control_dt)
        self.target = np.zeros_like(self.kp)
        self.reference = np.zeros_like(self.kp)

    def reset(self, q: np.ndarray) -> None:
        """Hold `q`: target and reference both there."""
        self.target = np.array(q, dtype=float)
        self.reference = np.array(q, dtype=float)

    def torque(self, q: np.ndarray, dq: np.ndarray, bias: np.ndarray) -> np.ndarray:
        step = np.clip(self.target - self.reference, -self.vmax * self.dt, self.vmax * self.dt)
        self.reference = self.reference + step
        tau = self.kp * (self.reference - q) - self.kd * dq + bias
        # Above the velocity limit, brake harder (the real arms fault; the sim keeps going but stays within).
        over = np.abs(dq) > self.vmax
        if over.any():
            tau = np.where(over, tau - 2.0 * self.kd * (dq - np.sign(dq) * self.vmax), tau)
        return np.clip(tau, -self.tmax, self.tmax)


class GripperDrive:
    """Two fingers on one target: P control with a force limit per finger, the target approached no faster than
    `speed` (like the real grippers' closing speed, so fingers do not slam into what they grasp). The damping
    lives in the model's finger joints, where the integrator treats it implicitly."""

    def __init__(self, travel: float, max_force: float, stiffness: float = 3000.0, speed: float = 0.1,
                 control_dt: float = 0.002):
        self.travel = float(travel)
        self.max_force = float(max_force)
        self.kp = float(stiffness)
        self.step = float(speed) * float(control_dt)
        self.command = 0.0  # 0 open .. 1 closed
        self.reference = self.travel

    def reset(self, command: float = 0.0) -> None:
        self.command = command
        self.reference = self.travel * (1.0 - command)

    def force(self, finger_q: np.ndarray) -> np.ndarray:
        target = self.travel * (1.0 - self.command)
        self.reference += float(np.clip(target - self.reference, -self.step, self.step))
        return np.clip(self.kp * (self.reference - finger_q), -self.max_force, self.max_force)

    def position(self, finger_q: np.ndarray) -> float:
        """Normalised gripper position: 0 open .. 1 closed."""
        return float(np.clip(1.0 - np.mean(finger_q) / self.travel, 0.0, 1.0))
