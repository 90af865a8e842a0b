"""Helpers for scripted experts: a speed-limited Cartesian goal follower turned into joint targets by IK.

The expert stands in for a person, who watches the robot and corrects: besides moving its commanded point
toward the goal, the mover integrates the gap between that point and where the follower's TCP really is (the
leader-follower chain lags and yields under force feedback) and adds it to the IK target, in free motion and once the commanded point has
stopped (in contact the gap is the contact's doing; while moving it is ordinary tracking delay). A `push` (how far into a contact to press) is added on top and left
out of that correction, so pressing is not undone.
"""

from __future__ import annotations

import numpy as np

from factr_mujoco.ik import ArmIK

SERVO_GAIN = 2.0  # 1/s: the correction closes a TCP error in about half a second
SERVO_LIMIT = 0.08  # m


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
        self.offset = np.zeros(3)
        self.t = None

    def step(self, goal, t: float, speed: float | None = None, push=None, correct: bool = True) -> np.ndarray:
        """`correct=False` holds the correction (in contact the TCP error is the contact's, not the arm's lag)."""
        dt = 0.0 if self.t is None else max(0.0, t - self.t)
        self.t = t
        delta = np.asarray(goal, float) - self.point
        dist = np.linalg.norm(delta)
        reach = (speed or self.speed) * dt
        self.point = self.point + (delta if dist <= reach else delta * (reach / dist))
        error = self.point - self.tcp()
        push = np.zeros(3) if push is None else np.asarray(push, float)
        norm = np.linalg.norm(push)
        if norm > 1e-9:  # along the push the gap is the contact's doing: leave it
            error -= (error @ push) / norm**2 * push
        if correct and dist <= reach:  # only a standing error: while moving, the lag is the arm's normal delay
            self.offset = np.clip(self.offset + SERVO_GAIN * dt * error, -SERVO_LIMIT, SERVO_LIMIT)
        self.q = self.ik.solve(self.q, self.point + self.offset + push, self.rotation, iters=20)
        return self.q

    def at(self, goal, tol: float = 0.005) -> bool:
        return np.linalg.norm(np.asarray(goal) - self.point) < tol

    def arrived(self, goal, tol: float = 0.005, tcp_tol: float = 0.008) -> bool:
        """The commanded point is at `goal` and the real TCP has caught up."""
        return self.at(goal, tol) and np.linalg.norm(self.tcp() - np.asarray(goal)) < tcp_tol

    def tcp(self) -> np.ndarray:
        return self.arm.world.data.site_xpos[self.arm.tcp_site].copy()
