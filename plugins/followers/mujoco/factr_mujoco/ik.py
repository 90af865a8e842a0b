"""Damped least-squares inverse kinematics of one arm's TCP site, on a scratch MjData (the world is untouched).

Used by the scripted experts (privileged state -> joint targets) and to find start postures.
"""

from __future__ import annotations

import numpy as np


def down_rotation(yaw: float = 0.0) -> np.ndarray:
    """Tool frame pointing down (tool z = -world z), tool x at `yaw` about world z (columns = tool axes)."""
    c, s = np.cos(yaw), np.sin(yaw)
    x = np.array([c, s, 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return np.column_stack([x, np.cross(z, x), z])


def rotation_error(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Axis-angle vector (world frame) rotating `current` onto `target`."""
    r = target @ current.T
    skew = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])  # 2 sin(angle) axis
    angle = np.arccos(np.clip((np.trace(r) - 1) / 2, -1.0, 1.0))
    if angle < 1e-4:  # (nearly) aligned: sin(angle) ~ angle; a tiny skew part must not read as half a turn
        return skew / 2.0
    if np.pi - angle > 1e-4:
        return skew / (2.0 * np.sin(angle)) * angle
    w, v = np.linalg.eigh(r + np.eye(3))  # half a turn: the axis is the eigenvector of eigenvalue 2
    return np.pi * v[:, -1]


class ArmIK:
    def __init__(self, world, arm_index: int):
        import mujoco

        self.m = world.model
        self.d = mujoco.MjData(self.m)
        self.arm = world.arm(arm_index)
        self.lower = self.arm.model.lower
        self.upper = self.arm.model.upper
        self.rest = self.arm.model.home

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        import mujoco

        self.d.qpos[self.arm.qpos] = q
        mujoco.mj_kinematics(self.m, self.d)
        return self.d.site_xpos[self.arm.tcp_site].copy(), self.d.site_xmat[self.arm.tcp_site].reshape(3, 3).copy()

    def solve(self, q0, pos, rot=None, iters: int = 60, damping: float = 1e-3, rot_weight: float = 0.5,
              null_gain: float = 0.05, tol: float = 2e-4) -> np.ndarray:
        """Joint angles putting the TCP at `pos` (and orientation `rot`, 3x3) starting from `q0`."""
        import mujoco

        q = np.array(q0, float)
        jacp = np.zeros((3, self.m.nv))
        jacr = np.zeros((3, self.m.nv))
        dofs = self.arm.dofs
        for it in range(iters):
            x, r = self.fk(q)
            err = [np.asarray(pos) - x]
            if rot is not None:
                err.append(rot_weight * rotation_error(r, rot))
            e = np.concatenate(err)
            if e @ e < tol * tol:
                break
            mujoco.mj_comPos(self.m, self.d)
            mujoco.mj_jacSite(self.m, self.d, jacp, jacr, self.arm.tcp_site)
            j = jacp[:, dofs] if rot is None else np.vstack([jacp[:, dofs], rot_weight * jacr[:, dofs]])
            pinv = j.T @ np.linalg.inv(j @ j.T + damping * np.eye(j.shape[0]))
            dq = pinv @ e
            # pull toward the rest posture in the null space, so the elbow stays where a person would keep it
            if it == 0:  # once per call: the damped projection leaks a little into the task
                pull = null_gain * (self.rest - q)
                dq += pull - pinv @ (j @ pull)
            q = np.clip(q + np.clip(dq, -0.3, 0.3), self.lower, self.upper)
        return q
