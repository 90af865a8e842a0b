"""Helpers for scripted experts: a speed-limited Cartesian goal follower turned into joint targets by IK.

The expert stands in for a person, who watches the robot and corrects: besides moving its commanded point
toward the goal, the mover integrates the gap between that point and where the follower's TCP really is (the
leader-follower chain lags and yields under force feedback) and adds it to the IK target, in free motion and once the commanded point has
stopped (in contact the gap is the contact's doing; while moving it is ordinary tracking delay). A `push` (how far into a contact to press) is added on top and left
out of that correction, so pressing is not undone.
"""

from __future__ import annotations

import numpy as np

from factr_mujoco.ik import ArmIK, rotation_error

SERVO_GAIN = 2.0  # 1/s: the correction closes a TCP error in about half a second
SERVO_LIMIT = 0.08  # m


class CartesianMover:
    """Moves a commanded TCP point toward a goal no faster than `speed` (m/s) and solves IK for it, warm-started
    from its own last solution so the joint targets are smooth.

    The hand's orientation is `rotation` from the first step, unless `turn_speed` (rad/s) is given: then it turns
    from where the hand points now to `rotation` no faster than that, as a person would. Without it a hand that
    starts far from `rotation` is asked to jump (over 1 rad of wrist at once), which a teleop or eval safety path
    answers with its slow start-up alignment while the script runs on ahead."""

    def __init__(self, world, arm_index: int, rotation: np.ndarray, speed: float = 0.25,
                 turn_speed: float | None = None):
        self.ik = ArmIK(world, arm_index)
        self.arm = world.arm(arm_index)
        self.goal_rotation = np.asarray(rotation, float)
        self.turn_speed = turn_speed
        self.speed = speed
        self.q = self.arm.q()
        self.point, now = self.ik.fk(self.q)
        if turn_speed is not None:
            self.rotation = now  # the arm is there already: the first target is exactly where it stands
        else:
            self.rotation = self.goal_rotation
            self.q = self.ik.solve(self.q, self.point, self.rotation, iters=200)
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
        if self.turn_speed is not None:
            self.rotation = turn_toward(self.rotation, self.goal_rotation, self.turn_speed * dt)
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
        """The commanded point is at `goal` and the commanded hand has finished turning."""
        return np.linalg.norm(np.asarray(goal) - self.point) < tol and self.turned()

    def turned(self, tol: float = 1e-3) -> bool:
        return rotation_angle(self.rotation.T @ self.goal_rotation) < tol

    def arrived(self, goal, tol: float = 0.005, tcp_tol: float = 0.008) -> bool:
        """The commanded point is at `goal` and the real TCP has caught up."""
        return self.at(goal, tol) and np.linalg.norm(self.tcp() - np.asarray(goal)) < tcp_tol

    def tcp(self) -> np.ndarray:
        return self.arm.world.data.site_xpos[self.arm.tcp_site].copy()


def rotation_angle(rotation: np.ndarray) -> float:
    """The angle (rad) of a rotation matrix."""
    return float(np.arccos(np.clip((np.trace(rotation) - 1.0) / 2.0, -1.0, 1.0)))


def turn_toward(current: np.ndarray, goal: np.ndarray, max_angle: float) -> np.ndarray:
    """`current` turned toward `goal` about their common axis by at most `max_angle` rad (the goal itself when
    closer): the IK's own axis-angle error, shortened, applied with Rodrigues' formula."""
    error = rotation_error(current, goal)  # world frame: rotates current onto goal
    angle = float(np.linalg.norm(error))
    if angle <= max_angle:
        return goal.copy()
    x, y, z = error / angle
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    step = np.eye(3) + np.sin(max_angle) * k + (1.0 - np.cos(max_angle)) * (k @ k)
    return step @ current
