"""The core's task conformance suite, for both shipped tasks."""

from factr_mujoco.configs import BoxLiftConfig, PivotConfig
from factr_mujoco.tasks.box_lift import BoxLiftTask
from factr_mujoco.tasks.pivot import PivotTask
from factr_mujoco.testing import MujocoTaskConformance


class TestPivotContract(MujocoTaskConformance):
    def make_task(self):
        return PivotTask(PivotConfig())


class TestBoxLiftContract(MujocoTaskConformance):
    def make_task(self):
        return BoxLiftTask(BoxLiftConfig())
