"""fruit_pick_place: the bowl criterion, the bruise limit, the gentle-grasp expert."""

import numpy as np
import pydantic
import pytest

from factr_mujoco.configs import FruitPickPlaceConfig, MujocoFollowerConfig
from factr_mujoco.ik import ArmIK, down_rotation
from factr_mujoco.tasks.fruit import FruitPickPlaceTask
from factr_mujoco.tasks.rollout import run_expert_episode
from factr_mujoco.world import MujocoWorld


def make(arm="panda"):
    task = FruitPickPlaceTask(FruitPickPlaceConfig())
    world = MujocoWorld(task=task)
    world.add_arm(0, MujocoFollowerConfig(arm=arm))
    task.reset(world, np.random.default_rng(0), task.default_variant())
    return task, world


def hold(task, world, seconds):
    for _ in range(int(round(seconds / 0.01))):
        world.advance(0.01)
        task.update(world, world.sim_time)


def test_fruit_in_the_bowl_counts_on_the_table_does_not():
    task, world = make()
    hold(task, world, 1.0)
    assert not task.success(world) and not task.in_bowl(world)
    r = task.half_width(task.variant)
    world.set_object_pose([task.config.bowl_x, task.config.bowl_y, 0.008 + r + 0.002], [1, 0, 0, 0])
    hold(task, world, 0.3)
    assert task.in_bowl(world) and not task.success(world)  # not for 0.5 s yet
    hold(task, world, 0.4)
    assert task.success(world)


def test_a_squeezed_fruit_is_bruised_even_in_the_bowl():
    task, world = make()
    arm = world.arm(0)
    pos, _ = world.object_pose()
    q = ArmIK(world, 0).solve(arm.q(), [pos[0], pos[1], pos[2] + 0.01], down_rotation(np.pi / 4), iters=300)
    arm.set_q(q)
    arm.gripper.command = 1.0  # fully closed: the fingers' 35 N each
    hold(task, world, 1.0)
    assert task.peak_grip > task.config.max_grip_force and task.bruised()
    arm.gripper.command = 0.0
    arm.set_q(arm.model.home)
    r = task.half_width(task.variant)
    world.set_object_pose([task.config.bowl_x, task.config.bowl_y, 0.008 + r + 0.002], [1, 0, 0, 0])
    hold(task, world, 1.0)
    assert task.in_bowl(world) and not task.success(world)


def test_fruit_variants_are_validated():
    with pytest.raises(pydantic.ValidationError, match="grasps at most"):
        FruitPickPlaceConfig(objects={"big": [{"name": "melon", "shape": "sphere", "size": [0.05]}]})
    with pytest.raises(pydantic.ValidationError, match="objects.x.0.shape"):
        FruitPickPlaceConfig(objects={"x": [{"name": "banana", "shape": "capsule", "size": [0.02, 0.06]}]})


@pytest.mark.parametrize("arm", ["panda", "iiwa14"])
def test_expert_places_the_train_fruit_gently(arm):
    # one seed per train fruit here (CI budget); benchmarks/sim.py measures 20 seeded episodes
    task, world = make(arm)
    for v in task.object_set("train"):
        result = run_expert_episode(world, task, 0, v)
        assert result.success
        assert 0.5 * task.config.max_grip_force < task.peak_grip <= task.config.max_grip_force  # held, gently
