"""box_lift: two arms in one world, success detector, seeded resets, expert."""

import numpy as np
import pydantic
import pytest

from factr_api.errors import ConfigError
from factr_api.interfaces import BuildContext
from factr_mujoco.camera import MujocoCamera
from factr_mujoco.configs import BoxLiftConfig, MujocoCameraConfig, MujocoFollowerConfig, PivotConfig
from factr_mujoco.follower import MujocoFollower
from factr_mujoco.tasks.box_lift import BoxLiftTask
from factr_mujoco.tasks.pivot import PivotTask
from factr_mujoco.tasks.rollout import run_expert_episode
from factr_mujoco.world import MujocoWorld


def make(arm="panda", config=None):
    task = BoxLiftTask(config or BoxLiftConfig())
    world = MujocoWorld(task=task)
    for i in range(2):
        world.add_arm(i, MujocoFollowerConfig(arm=arm))
    return task, world


def hold(task, world, seconds):
    for _ in range(int(round(seconds / 0.01))):
        world.advance(0.01)
        task.update(world, world.sim_time)


def test_success_needs_the_box_clear_of_the_table_for_two_seconds():
    task, world = make()
    task.reset(world, np.random.default_rng(0), task.default_variant())
    hold(task, world, 2.5)
    assert not task.success(world) and task.clearance(world) < 0.005  # resting on the table
    world.model.opt.gravity[:] = 0.0  # a constructed state: the box floats where we put it
    pos, quat = world.object_pose()
    world.set_object_pose(pos + [0, 0, 0.03], quat)  # 3 cm up: not high enough
    hold(task, world, 2.5)
    assert not task.success(world)
    world.set_object_pose(pos + [0, 0, 0.08], quat)  # 8 cm up
    hold(task, world, 1.5)
    assert not task.success(world)  # not for 2 s yet
    hold(task, world, 0.6)
    assert task.success(world)
    task.perturb(world, np.random.default_rng(3))
    assert not task.success(world) and task.clearance(world) < 0.005


def test_two_followers_share_the_scene_and_the_wrist_cameras_are_named_per_arm():
    task = BoxLiftTask(BoxLiftConfig())
    ctx = BuildContext(task=task, seed=0)
    followers = []
    for i in range(2):
        ctx.arm_index = i
        followers.append(MujocoFollower.from_config(MujocoFollowerConfig(), ctx))
        ctx.follower = followers[-1]
    world = followers[0].sim_world
    assert world is followers[1].sim_world and world.n_arms == 2
    assert {"wrist_left", "wrist_right", "front"} <= set(world.camera_names) and "wrist" not in world.camera_names
    left = MujocoCamera.from_config(MujocoCameraConfig(name="wrist_left", width=96, height=96), ctx)
    right = MujocoCamera.from_config(MujocoCameraConfig(name="wrist_right", width=96, height=96), ctx)
    assert not np.array_equal(left.read().image, right.read().image)
    base_y = [world.data.body(f"arm{i}/panda_link0").xpos[1] for i in range(2)]
    assert base_y == pytest.approx([0.35, -0.35])


def test_a_one_arm_task_refuses_a_second_arm():
    ctx = BuildContext(task=PivotTask(PivotConfig()))
    MujocoFollower.from_config(MujocoFollowerConfig(), ctx)
    ctx.arm_index = 1
    with pytest.raises(ConfigError, match="1 arm"):
        MujocoFollower.from_config(MujocoFollowerConfig(), ctx)


def test_same_seed_same_episode():
    task, world = make()
    a = run_expert_episode(world, task, seed=2, max_duration_s=4.0, stop_on_success=False)
    b = run_expert_episode(world, task, seed=2, max_duration_s=4.0, stop_on_success=False)
    np.testing.assert_array_equal(np.array(a.object_trace), np.array(b.object_trace))


def test_box_variants_are_validated():
    with pytest.raises(pydantic.ValidationError, match="does not fit between the two arms"):
        BoxLiftConfig(objects={"big": [{"name": "crate", "size": [0.1, 0.3, 0.1]}]})
    with pytest.raises(pydantic.ValidationError, match="off the table"):
        BoxLiftConfig(object_x=1.15, objects={"edge": [{"name": "b", "size": [0.08, 0.1, 0.1]}]})
    with pytest.raises(pydantic.ValidationError, match="objects.s.0.shape"):
        BoxLiftConfig(objects={"s": [{"name": "ball", "shape": "sphere", "size": [0.1]}]})
    task = BoxLiftTask(BoxLiftConfig(objects={"mine": [{"name": "b", "size": [0.06, 0.09, 0.08], "mass": 0.2}]}))
    assert task.object_set("mine")[0].size == (0.06, 0.09, 0.08)


@pytest.mark.parametrize("arm", ["panda", "iiwa14"])
def test_expert_lifts_the_train_boxes(arm):
    # one seed per train object here (CI budget); benchmarks/sim.py measures 20 seeded episodes
    task, world = make(arm)
    results = [run_expert_episode(world, task, 0, v) for v in task.object_set("train")]
    assert all(r.success for r in results)
    assert all(r.duration_s < task.max_duration_s for r in results)
