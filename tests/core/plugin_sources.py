"""Source text of small plugin modules the core tests install into a temporary site folder."""

GOOD_FOLLOWER = '''
from typing import Literal
import numpy as np
from factr_api.config import PluginConfig
from factr_api.interfaces import Follower
from factr_api.plugins import hookimpl
from factr_api.types import FollowerState


class FixtureArmConfig(PluginConfig):
    type: Literal["{type_name}"] = "{type_name}"
    rest: list[float] = [0.0, 0.0, 0.0]
    per_joint_fields = ("rest",)

    def declared_dof(self):
        return 3


class FixtureArm(Follower):
    type_name = "{type_name}"
    Config = FixtureArmConfig
    dof = 3
    joint_lower = np.full(3, -1.0)
    joint_upper = np.full(3, 1.0)
    velocity_limits = np.ones(3)
    torque_limits = np.ones(3)

    def __init__(self, config):
        self.config = config
        self.q = np.zeros(3)

    def connect(self):
        pass

    def read(self):
        return FollowerState(t=0.0, q=self.q.copy(), dq=np.zeros(3), tau_ext=np.zeros(3))

    def _command_impl(self, command):
        self.q = command.q.copy()

    def hold(self):
        pass


@hookimpl
def factr_register_followers(register):
    register(FixtureArm)
'''

BROKEN_MISSING_DEP = '''
import a_module_that_is_not_installed  # noqa: F401
'''
