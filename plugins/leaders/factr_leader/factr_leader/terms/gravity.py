"""Gravity compensation: the leader carries its own weight, so it stays where the operator lets go."""

from __future__ import annotations

import numpy as np

from factr_api.errors import ConfigError
from factr_api.interfaces import TorqueContext, TorqueTerm
from factr_leader.term_configs import GravityConfig


class GravityTerm(TorqueTerm):
    type_name = "gravity"
    Config = GravityConfig

    def __init__(self, config: GravityConfig):
        self.config = config
        self.gain = float(config.gain)

    def bind(self, leader, follower=None) -> None:
        if getattr(leader, "dynamics", None) is None:
            raise ConfigError("torque_terms", f"gravity needs a leader with a rigid-body model (leader.dynamics); "
                                              f"leader type '{getattr(leader, 'type_name', '?')}' has none")

    def compute(self, ctx: TorqueContext) -> np.ndarray:
        # ctx.gravity is g(q) from the leader model, computed once per tick for every term that needs it.
        return self.gain * ctx.gravity
