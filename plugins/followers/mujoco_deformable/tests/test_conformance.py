"""The core's conformance suites for both deformable tasks and the plugin's registration."""

import numpy as np

from factr_api.testing.conformance import RegistrationConformance, TaskConformance
from factr_mujoco.configs import MujocoFollowerConfig
from factr_mujoco.world import MujocoWorld
from factr_mujoco_deformable import plugin
from factr_mujoco_deformable.configs import FruitPickPlaceConfig, RollingDoughConfig


class _MujocoTaskConformance(TaskConformance):
    def make_world(self, task):
        world = MujocoWorld(task=task)
        world.add_arm(0, MujocoFollowerConfig())
        return world

    def object_pose(self, world):
        pos, quat = world.object_pose()
        return np.concatenate([pos, quat])

    def advance(self, world, seconds):
        world.advance(seconds)


class TestFruitPickPlaceConformance(_MujocoTaskConformance):
    def make_task(self):
        from factr_mujoco_deformable.fruit import FruitPickPlaceTask

        return FruitPickPlaceTask(FruitPickPlaceConfig())


class TestRollingDoughConformance(_MujocoTaskConformance):
    def make_task(self):
        from factr_mujoco_deformable.dough import RollingDoughTask

        return RollingDoughTask(RollingDoughConfig())


class TestRegistration(RegistrationConformance):
    plugin_module = plugin
    expected = {("task", "fruit_pick_place"), ("task", "rolling_dough")}


def test_registration_is_lazy():
    import subprocess
    import sys

    code = ("import sys; import factr_mujoco_deformable.plugin; "
            "bad = [m for m in ('mujoco', 'torch', 'scipy') if m in sys.modules]; print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "", f"the entry-point module imported {out}"
