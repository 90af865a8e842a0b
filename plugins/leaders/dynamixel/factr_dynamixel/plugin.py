"""Entry-point module: registers the Dynamixel leader lazily (dynamixel-sdk is imported only when it is built)."""

from factr_api.plugins import hookimpl
from factr_dynamixel.config import DynamixelLeaderConfig


@hookimpl
def factr_register_leaders(register):
    register("factr_dynamixel.leader:DynamixelLeader", config_cls=DynamixelLeaderConfig)
