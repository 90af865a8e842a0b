"""Entry-point module: registers the torque sources lazily."""

from factr_api.plugins import hookimpl
from factr_torque_sources.configs import GripperCurrentConfig, TauExtConfig, WristFTConfig


@hookimpl
def factr_register_torque_sources(register):
    register("factr_torque_sources.sources:TauExtSource", config_cls=TauExtConfig)
    register("factr_torque_sources.sources:GripperCurrentSource", config_cls=GripperCurrentConfig)
    register("factr_torque_sources.sources:WristFTSource", config_cls=WristFTConfig)
