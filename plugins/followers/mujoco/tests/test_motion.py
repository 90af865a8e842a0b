"""The scripted experts' motion helpers: the IK's rotation error, the bounded hand turn, and the Cartesian mover's
first target (a teleop or eval safety path e-gates a first target far from where the arm stands)."""

import numpy as np
import pytest

from factr_mujoco.configs import BoxLiftConfig, MujocoFollowerConfig
from factr_mujoco.ik import ArmIK, down_rotation, rotation_error
from factr_mujoco.tasks.box_lift import BoxLiftTask
from factr_mujoco.tasks.motion import CartesianMover, rotation_angle, turn_toward
from factr_mujoco.world import MujocoWorld


def about(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


@pytest.mark.parametrize("angle", [0.0, 1e-7, 1e-3, 0.5, 2.0, np.pi - 1e-3])
def test_rotation_error_is_the_axis_angle_between_the_frames(angle):
    start = about([0.3, -1.0, 0.4], 0.9)
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    target = about(axis, angle) @ start  # world-frame rotation applied to start
    np.testing.assert_allclose(rotation_error(start, target), axis * angle, atol=1e-7)


def test_rotation_error_of_half_a_turn_has_length_pi():
    start = down_rotation(0.2)
    err = rotation_error(start, about([0, 0, 1], np.pi) @ start)
    assert np.linalg.norm(err) == pytest.approx(np.pi) and abs(abs(err[2]) - np.pi) < 1e-6


def test_turn_toward_moves_at_most_the_step_and_arrives():
    current, goal = down_rotation(0.0), down_rotation(1.2)
    steps = 0
    while rotation_angle(current.T @ goal) > 0:
        nxt = turn_toward(current, goal, 0.1)
        assert rotation_angle(current.T @ nxt) <= 0.1 + 1e-9
        np.testing.assert_allclose(nxt.T @ nxt, np.eye(3), atol=1e-9)  # still a rotation
        current, steps = nxt, steps + 1
    assert steps == 12


def test_ik_leaves_an_arm_already_at_the_pose_where_it_is():
    task = BoxLiftTask(BoxLiftConfig())
    world = MujocoWorld(task=task)
    world.add_arm(0, MujocoFollowerConfig(arm="panda"))
    ik = ArmIK(world, 0)
    q = world.arm(0).q()
    pos, rot = ik.fk(q)
    np.testing.assert_allclose(ik.solve(q, pos, rot, iters=20), q, atol=1e-9)


def test_a_turning_mover_starts_where_the_arm_is_and_turns_at_its_speed():
    task = BoxLiftTask(BoxLiftConfig())
    world = MujocoWorld(task=task)
    world.add_arm(0, MujocoFollowerConfig(arm="panda"))
    task.reset(world, np.random.default_rng(0), task.default_variant())  # the arm at the task's start pose
    arm = world.arm(0)
    goal_rot = down_rotation(np.pi / 2)
    jump = CartesianMover(world, 0, goal_rot)  # the old behaviour: the hand is asked to turn at once
    assert np.abs(jump.q - arm.q()).max() > 0.5
    mover = CartesianMover(world, 0, goal_rot, turn_speed=1.0)
    start_point = mover.point.copy()
    q = mover.step(start_point, 0.0)
    np.testing.assert_allclose(q, arm.q(), atol=1e-9)  # first target: exactly where the arm stands
    total = rotation_angle(mover.rotation.T @ goal_rot)
    assert total > 0.5
    t, previous = 0.0, q
    while not mover.turned():
        t += 0.01
        q = mover.step(start_point, t)
        assert np.abs(q - previous).max() < 0.05  # 10 ms of turning is a small joint step
        previous = q
    assert t == pytest.approx(total / 1.0, abs=0.02) and mover.at(start_point)
    _, rot = mover.ik.fk(q)
    assert rotation_angle(rot.T @ goal_rot) < 0.01
