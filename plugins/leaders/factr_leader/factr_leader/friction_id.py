"""Identifying a leader's joint friction on the device, for the `friction` term.

For each joint, with the other joints held by a PD loop and gravity compensated by the leader's model:
- kinetic friction: the joint tracks slow constant-velocity sweeps, both ways, at a few speeds. At constant
  velocity the torque the tracking loop adds on top of gravity is the friction, so a least-squares fit of
  ``tau = c0 + mu_c sgn(v) + mu_v v`` over the sweeps gives the Coulomb and viscous coefficients. Sweeping both
  ways over the same range makes a gravity-model error (even in v) land in c0, not in mu_c.
- static friction: the joint is released and its torque ramped slowly both ways until it starts moving; half the
  difference of the two breakaway torques is mu_s (the same gravity-error cancellation).

Works on any `Leader` with a `dynamics` model: a simulated one is advanced on its clock, hardware is paced with
the wall clock. Torque is disabled on every exit path. The operator must not touch the leader meanwhile.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from factr_api.interfaces import Simulated


@dataclass
class FrictionEstimate:
    """Identified coefficients, (dof,) each; joints that were not identified keep 0 (see `identified`)."""

    mu_s: np.ndarray
    mu_c: np.ndarray
    mu_v: np.ndarray
    identified: list[int]
    fit_rms: np.ndarray  # N·m, residual of the kinetic fit per joint
    samples: dict = field(default_factory=dict)  # joint -> [(mean velocity, mean friction torque), ...]

    def friction_config(self, **extra) -> dict:
        """The `friction` torque-term config (as YAML would give it) with these coefficients."""
        return {"type": "friction", "mu_s": self.mu_s.round(5).tolist(), "mu_c": self.mu_c.round(5).tolist(),
                "mu_v": self.mu_v.round(5).tolist(), **extra}


class _Clock:
    """Advances a simulated leader by one tick, or keeps a hardware leader's loop at `rate_hz`."""

    def __init__(self, leader, rate_hz: float):
        self.leader = leader
        self.dt = 1.0 / rate_hz
        self.sim = isinstance(leader, Simulated)
        self._next = time.perf_counter()

    def tick(self) -> None:
        if self.sim:
            self.leader.advance(self.dt)
            return
        self._next += self.dt
        delay = self._next - time.perf_counter()
        if delay > 0:
            time.sleep(delay)


class _Rig:
    """PD hold + gravity compensation around which the sweeps run."""

    def __init__(self, leader, kp, kd, rate_hz):
        self.leader = leader
        self.dyn = leader.dynamics
        self.kp = np.broadcast_to(np.asarray(kp, dtype=float), (leader.dof,)).copy()
        self.kd = np.broadcast_to(np.asarray(kd, dtype=float), (leader.dof,)).copy()
        self.clock = _Clock(leader, rate_hz)
        self.dt = self.clock.dt

    def step(self, q_ref, dq_ref, free_joint: Optional[int] = None, free_torque: float = 0.0):
        s = self.leader.read()
        g = self.dyn.gravity(s.q)
        tau = g + self.kp * (q_ref - s.q) + self.kd * (dq_ref - s.dq)
        if free_joint is not None:
            tau[free_joint] = g[free_joint] + free_torque
        self.leader.write_torque(tau)
        self.clock.tick()
        return s, tau - g

    def move(self, q_ref_from, q_ref_to, joint: int, speed: float, record: bool, settle_fraction: float):
        """Track a constant-velocity ramp of one joint; return (mean dq, mean loop torque) past the transient."""
        q_ref = q_ref_from.copy()
        distance = q_ref_to[joint] - q_ref_from[joint]
        n = max(2, int(abs(distance) / speed / self.dt))
        v = distance / (n * self.dt)
        dq_ref = np.zeros_like(q_ref)
        dq_ref[joint] = v
        vel, torque = [], []
        for k in range(n):
            q_ref[joint] = q_ref_from[joint] + v * (k + 1) * self.dt
            s, loop = self.step(q_ref, dq_ref)
            if record and k >= settle_fraction * n:
                vel.append(s.dq[joint])
                torque.append(loop[joint])
        for _ in range(int(0.1 / self.dt)):  # come to rest at the end point
            self.step(q_ref, np.zeros_like(q_ref))
        if not record:
            return None
        return float(np.mean(vel)), float(np.mean(torque))

    def breakaway(self, q_hold, joint: int, direction: float, rate: float, threshold: float, limit: float):
        """Ramp the released joint's torque until it moves faster than `threshold`; the torque at that moment."""
        for _ in range(int(0.2 / self.dt)):
            self.step(q_hold, np.zeros_like(q_hold))
        torque = 0.0
        while abs(torque) < limit:
            torque += direction * rate * self.dt
            s, _ = self.step(q_hold, np.zeros_like(q_hold), free_joint=joint, free_torque=torque)
            if abs(s.dq[joint]) > threshold:
                break
        for _ in range(int(0.3 / self.dt)):  # catch the joint again
            self.step(q_hold, np.zeros_like(q_hold))
        return torque


def identify_friction(
    leader,
    joints: Optional[Sequence[int]] = None,
    velocities: Sequence[float] = (0.15, 0.3, 0.6),
    sweep_rad: float = 0.4,
    rate_hz: float = 500.0,
    kp: float | Sequence[float] = 6.0,
    kd: float | Sequence[float] = 0.3,
    settle_fraction: float = 0.6,
    breakaway_rate: float = 0.05,
    breakaway_velocity: float = 0.03,
) -> FrictionEstimate:
    """Identify static, Coulomb and viscous friction of `joints` (default: all) around the current pose.

    `leader` must be connected and expose `dynamics` (gravity). Each joint sweeps +/- sweep_rad/2 around its
    current angle at each of `velocities` (rad/s). Returns a `FrictionEstimate`; `.friction_config()` is ready for
    the job YAML.
    """
    if getattr(leader, "dynamics", None) is None:
        raise ValueError("friction identification needs a leader with a rigid-body model (leader.dynamics)")
    dof = leader.dof
    joints = list(range(dof)) if joints is None else [int(j) for j in joints]
    rig = _Rig(leader, kp, kd, rate_hz)
    mu_s, mu_c, mu_v, rms = np.zeros(dof), np.zeros(dof), np.zeros(dof), np.zeros(dof)
    samples: dict = {}
    limits = np.asarray(leader.torque_limits, dtype=float)
    try:
        home = leader.read().q.copy()
        for j in joints:
            low, high = home.copy(), home.copy()
            low[j] -= sweep_rad / 2
            high[j] += sweep_rad / 2
            rig.move(home, low, j, min(velocities), record=False, settle_fraction=settle_fraction)
            pts = []
            for v in velocities:
                pts.append(rig.move(low, high, j, v, record=True, settle_fraction=settle_fraction))
                pts.append(rig.move(high, low, j, v, record=True, settle_fraction=settle_fraction))
            rig.move(low, home, j, min(velocities), record=False, settle_fraction=settle_fraction)
            vel = np.array([p[0] for p in pts])
            tau = np.array([p[1] for p in pts])
            design = np.column_stack([np.ones_like(vel), np.sign(vel), vel])
            coef, *_ = np.linalg.lstsq(design, tau, rcond=None)
            mu_c[j], mu_v[j] = coef[1], coef[2]
            rms[j] = float(np.sqrt(np.mean((design @ coef - tau) ** 2)))
            samples[j] = list(zip(vel.tolist(), tau.tolist()))
            up = rig.breakaway(home, j, +1.0, breakaway_rate, breakaway_velocity, 0.5 * limits[j])
            down = rig.breakaway(home, j, -1.0, breakaway_rate, breakaway_velocity, 0.5 * limits[j])
            mu_s[j] = 0.5 * (up - down)
    finally:
        leader.disable_torque()
    return FrictionEstimate(mu_s=mu_s, mu_c=mu_c, mu_v=mu_v, identified=joints, fit_rms=rms, samples=samples)
