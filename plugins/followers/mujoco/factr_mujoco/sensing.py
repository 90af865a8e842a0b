"""External joint torque from contacts, and the sensor model that makes it look like a real arm's estimate.

The torque contacts exert on the joints is Jᵀ f summed over the contacts touching the arm. MuJoCo already holds
every constraint row's Jacobian and force (`efc_J`, `efc_force`); keeping only the contact rows (joint-limit,
friction-loss and equality rows are zeroed) and mapping them with one `mj_mulJacTVec` gives exactly that sum,
for every arm at once. Arms do not collide with themselves or each other in these scenes, so every contact on an
arm is external. `contact_joint_torques_by_contact` is the same sum written contact by contact (mj_contactForce
and mj_jac), kept as the readable definition and for scenes where that assumption would not hold.
"""

from __future__ import annotations

import numpy as np


def contact_joint_torques(model, data, arm_dofs: list[np.ndarray]) -> list[np.ndarray]:
    """Per arm, the joint torques (N·m) that contacts exert on it (`arm_dofs[k]`: dof addresses of arm k)."""
    import mujoco

    if data.ncon == 0 or data.nefc == 0:
        return [np.zeros(len(d)) for d in arm_dofs]
    contact_rows = data.efc_type >= int(mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS)
    force = np.where(contact_rows, data.efc_force, 0.0)
    generalized = np.zeros(model.nv)
    mujoco.mj_mulJacTVec(model, data, generalized, force)
    return [generalized[d] for d in arm_dofs]


def contact_joint_torques_by_contact(model, data, body_arm: np.ndarray, arm_dofs: list[np.ndarray]) -> list[np.ndarray]:
    """Per arm, the joint torques (N·m) that contacts exert on it. `body_arm[b]` is the arm index owning body
    `b` (-1 for none); `arm_dofs[k]` the dof addresses of arm k's joints."""
    import mujoco

    out = [np.zeros(len(d)) for d in arm_dofs]
    if data.ncon == 0:
        return out
    wrench = np.zeros(6)
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    for i in range(data.ncon):
        con = data.contact[i]
        if con.efc_address < 0:  # excluded or inactive contact: no force
            continue
        # A side that is a flex (dough, fruit skin) has geom -1: never part of an arm (indexing with -1 would
        # silently take the last geom's body).
        b1 = model.geom_bodyid[con.geom1] if con.geom1 >= 0 else -1
        b2 = model.geom_bodyid[con.geom2] if con.geom2 >= 0 else -1
        a1 = body_arm[b1] if b1 >= 0 else -1
        a2 = body_arm[b2] if b2 >= 0 else -1
        if a1 == a2:
            continue  # not an arm contact, or internal to one arm
        mujoco.mj_contactForce(model, data, i, wrench)
        frame = con.frame.reshape(3, 3)  # rows: normal (geom1 -> geom2), tangents
        force_on_2 = frame.T @ wrench[:3]
        torque_on_2 = frame.T @ wrench[3:]
        for arm, body, sign in ((a1, b1, -1.0), (a2, b2, 1.0)):
            if arm < 0:
                continue
            mujoco.mj_jac(model, data, jacp, jacr, con.pos, body)
            dofs = arm_dofs[arm]
            out[arm] += sign * (jacp[:, dofs].T @ force_on_2 + jacr[:, dofs].T @ torque_on_2)
    return out


class TorqueSensorModel:
    """bias + first-order low-pass(raw + white noise), sampled once per control tick.

    A Franka's estimated external torque carries offsets of a few tenths of a N·m that drift between sessions
    and noise of about 0.1 N·m; the defaults follow that. `seed` makes a run repeatable: the bias is drawn at
    `reset` and the noise from the same generator.
    """

    def __init__(self, dof: int, control_dt: float, bias_std: float = 0.2, noise_std: float = 0.05,
                 lowpass_hz: float = 50.0, bias=None):
        self.dof = dof
        self.dt = control_dt
        self.bias_std = bias_std
        self.noise_std = noise_std
        self.fixed_bias = None if bias is None else np.asarray(bias, dtype=float)
        self.alpha = 1.0 if lowpass_hz <= 0 else control_dt / (control_dt + 1.0 / (2 * np.pi * lowpass_hz))
        self.bias = np.zeros(dof)
        self.value = np.zeros(dof)
        self.raw = np.zeros(dof)
        self._rng = np.random.default_rng(0)
        self._filtered = np.zeros(dof)
        self._noise, self._noise_i = np.zeros((0, dof)), 0

    def reset(self, seed: int) -> None:
        self._rng = np.random.default_rng(seed)
        if self.fixed_bias is not None:
            self.bias = self.fixed_bias.copy()
        else:
            self.bias = self._rng.normal(0.0, self.bias_std, self.dof) if self.bias_std > 0 else np.zeros(self.dof)
        self._filtered = np.zeros(self.dof)
        self.raw = np.zeros(self.dof)
        self.value = self.bias.copy()
        self._noise, self._noise_i = np.zeros((0, self.dof)), 0

    def update(self, raw: np.ndarray) -> np.ndarray:
        self.raw = raw
        noisy = raw + self._next_noise() if self.noise_std > 0 else raw
        self._filtered = self._filtered + self.alpha * (noisy - self._filtered)
        self.value = self._filtered + self.bias
        return self.value

    def _next_noise(self) -> np.ndarray:
        """One tick of noise; drawn 1000 ticks at a time (one generator call instead of one per tick, the same
        sequence for a seed)."""
        if self._noise_i >= len(self._noise):
            self._noise = self._rng.normal(0.0, self.noise_std, (1000, self.dof))
            self._noise_i = 0
        self._noise_i += 1
        return self._noise[self._noise_i - 1]
