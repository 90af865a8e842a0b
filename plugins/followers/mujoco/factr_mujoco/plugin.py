"""Entry-point module: registers the MuJoCo follower, camera and tasks lazily (no MuJoCo import here)."""

from factr_api.plugins import hookimpl
from factr_mujoco.configs import BoxLiftConfig, MujocoCameraConfig, MujocoFollowerConfig, PivotConfig


@hookimpl
def factr_register_followers(register):
    register("factr_mujoco.follower:MujocoFollower", config_cls=MujocoFollowerConfig)


@hookimpl
def factr_register_cameras(register):
    register("factr_mujoco.camera:MujocoCamera", config_cls=MujocoCameraConfig)


@hookimpl
def factr_register_tasks(register):
    register("factr_mujoco.tasks.pivot:PivotTask", config_cls=PivotConfig)
    register("factr_mujoco.tasks.box_lift:BoxLiftTask", config_cls=BoxLiftConfig)
