"""The core's task conformance suite, for both shipped tasks."""

import numpy as np

from factr_api.testing.conformance import TaskConformance
from factr_mujoco.configs import BoxLiftConfig, MujocoFollowerConfig, PivotConfig
from factr_mujoco.tasks.box_lift import BoxLiftTask
from factr_mujoco.tasks.pivot import PivotTask
from factr_mujoco.world import MujocoWorld


class _MujocoTaskContract(TaskConformance):
    def make_world(self, task):
        world = MujocoWorld(task=task)
        for i in range(task.arms):
            world.add_arm(i, MujocoFollowerConfig())
        return world

    def object_pose(self, world):
        pos, quat = world.object_pose()
        return np.concatenate([pos, quat])

    def advance(self, world, seconds):
        world.advance(seconds)


class TestPivotContract(_MujocoTaskContract):
    def make_task(self):
        return PivotTask(PivotConfig())


class TestBoxLiftContract(_MujocoTaskContract):
    def make_task(self):
        return BoxLiftTask(BoxLiftConfig())
