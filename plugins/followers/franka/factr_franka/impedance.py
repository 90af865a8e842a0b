"""The joint-impedance law the 1 kHz loop sends in torque mode.

``tau = K (q_ref - q) + D (dq_ref - dq) [+ coriolis]``, torque-rate limited and saturated. The robot adds its
own gravity compensation to commanded torques, so gravity is not part of the law; Coriolis is optional because
libfranka's model provides it and it matters only at speed.
"""

from __future__ import annotations

import numpy as np

from factr_franka.limits import JointLimits
from factr_franka.rate_limiter import MotionState, limit_torque_rate


class JointImpedanceLaw:
    def __init__(self, stiffness, damping, limits: JointLimits):
        self.stiffness = np.asarray(stiffness, dtype=np.float64)
        self.damping = np.asarray(damping, dtype=np.float64)
        self.limits = limits
        self._last_tau = np.zeros_like(self.stiffness)

    def reset(self, tau=None) -> None:
        """Restart from `tau` (default zero) so the rate limit ramps from what the robot last received."""
        self._last_tau = np.zeros_like(self.stiffness) if tau is None else np.asarray(tau, dtype=np.float64)

    def raw(self, ref: MotionState, q: np.ndarray, dq: np.ndarray, coriolis=None) -> np.ndarray:
        tau = self.stiffness * (ref.q - q) + self.damping * (ref.dq - dq)
        if coriolis is not None:
            tau = tau + np.asarray(coriolis, dtype=np.float64)
        return tau

    def __call__(self, ref: MotionState, q: np.ndarray, dq: np.ndarray, dt: float, coriolis=None) -> np.ndarray:
        tau = limit_torque_rate(self.raw(ref, q, dq, coriolis), self._last_tau, self.limits, dt)
        self._last_tau = tau
        return tau
