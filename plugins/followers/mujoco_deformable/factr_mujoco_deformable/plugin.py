"""Entry-point module: registers the deformable tasks lazily (no MuJoCo import here)."""

from factr_api.plugins import hookimpl
from factr_mujoco_deformable.configs import FruitPickPlaceConfig, RollingDoughConfig


@hookimpl
def factr_register_tasks(register):
    register("factr_mujoco_deformable.fruit:FruitPickPlaceTask", config_cls=FruitPickPlaceConfig)
    register("factr_mujoco_deformable.dough:RollingDoughTask", config_cls=RollingDoughConfig)
