"""Entry-point module: registers the toy arm and its toy leader with factr."""

from factr_api.plugins import hookimpl


@hookimpl
def factr_register_followers(register):
    from factr_toy_arm.arm import ToyArm

    register(ToyArm)


@hookimpl
def factr_register_leaders(register):
    from factr_toy_arm.leader import ToyLeader

    register(ToyLeader)
