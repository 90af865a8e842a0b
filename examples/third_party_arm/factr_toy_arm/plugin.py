"""Entry-point module: registers the toy arm with factr."""

from factr_api.plugins import hookimpl
from factr_toy_arm.arm import ToyArm


@hookimpl
def factr_register_followers(register):
    register(ToyArm)
