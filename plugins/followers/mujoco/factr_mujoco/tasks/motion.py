"""Helpers for scripted experts: a speed-limited Cartesian goal follower turned into joint targets by IK."""

from __future__ import annotations

import numpy as np

from factr_mujoco.ik import ArmIK


class CartesianMover:
    """Moves a commanded TCP point toward a goal no faster than `speed` (m/s) and solves IK for it, warm-started
    from its own last solution so the joint targets are smooth."""

    def __init__(self, world, arm_index: int, rotation: np.ndarray, speed: float = 0.25):
        self.ik = ArmIK(world, arm_index)
        self.arm = world.arm(arm_index)
        self.rotation = rotation
        self.speed = speed
        self.q = self.arm.q()
        self.point, _ = self.ik.fk(self.q)
        self.q = self.ik.solve(self.q, self.point, rotation, iters=200)
        self.t = None

    def step(self, goal, t: float, speed: float | None = None) -> np.ndarray:
        dt = 0.0 if self.t is None else max(0.0, t - self.t)
        self.t = t
        delta = np.asarray(goal, float) - self.point
        dist = np.linalg.norm(delta)
        reach = (speed or self.speed) * dt
        self.point = self.point + (delta if dist <= reach else delta * (reach / dist))
        self.q = self.ik.solve(self.q, self.point, self.rotation, iters=20)
        return self.q

    def at(self, goal, tol: float = 0.005) -> bool:
        return np.linalg.norm(np.asarray(goal) - self.point) < tol

    def arrived(self, goal, tol: float = 0.005, tcp_tol: float = 0.008) -> bool:
        """The commanded point is at `goal` and the real TCP has caught up (the arm lags its target)."""
        return self.at(goal, tol) and np.linalg.norm(self.tcp() - np.asarray(goal)) < tcp_tol

    def tcp(self) -> np.ndarray:
        return self.arm.world.data.site_xpos[self.arm.tcp_site].copy()
