"""Gravity compensation: the leader carries its own weight, so it stays where the operator lets go."""

from __future__ import annotations

import numpy as np

from factr_api.interfaces import TorqueContext, TorqueTerm
from factr_leader.term_configs import GravityConfig


class GravityTerm(TorqueTerm):
    type_name = "gravity"
    Config = GravityConfig

    def __init__(self, config: GravityConfig):
        self.config = config
        self.gain = float(config.gain)

    def compute(self, ctx: TorqueContext) -> np.ndarray:
        # ctx.gravity is g(q) from the leader model, computed once per tick for every term that needs it.
        return self.gain * ctx.gravity
