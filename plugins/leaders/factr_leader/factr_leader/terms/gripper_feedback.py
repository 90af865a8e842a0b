"""Gripper force feedback from the follower gripper's motor current (paper eq. 2):
tau_h,t = alpha (-k_h I_g,t) + (1 - alpha) tau_h,t-1. The EMA smooths the noisy current reading; a current that
stops arriving (older than `stale_after_s`) counts as zero, so the trigger's push decays instead of sticking."""

from __future__ import annotations

import math

from factr_api.interfaces import TorqueContext, TorqueTerm
from factr_leader.term_configs import GripperFeedbackConfig


class GripperFeedbackTerm(TorqueTerm):
    uses_follower = True  # the safety supervisor fades this term out when the follower goes stale
    type_name = "gripper_feedback"
    Config = GripperFeedbackConfig
    target = "gripper"

    def __init__(self, config: GripperFeedbackConfig):
        self.config = config
        self.alpha = float(config.alpha)
        self.k_h = float(config.k_h)
        self._tau = 0.0

    def reset(self) -> None:
        self._tau = 0.0

    def compute(self, ctx: TorqueContext) -> float:
        f = ctx.follower
        current = 0.0
        if f is not None and f.gripper_current is not None and ctx.follower_age <= self.config.stale_after_s:
            current = float(f.gripper_current)
            if not math.isfinite(current):  # a corrupt reading counts as no reading
                current = 0.0
        self._tau = self.alpha * (-self.k_h * current) + (1.0 - self.alpha) * self._tau
        return self._tau
