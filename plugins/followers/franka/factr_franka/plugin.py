"""Entry-point module: registers the `franka` follower lazily (pylibfranka is imported only when one is built)."""

from factr_api.plugins import hookimpl
from factr_franka.config import FrankaConfig


@hookimpl
def factr_register_followers(register):
    register("factr_franka.follower:FrankaFollower", config_cls=FrankaConfig)
