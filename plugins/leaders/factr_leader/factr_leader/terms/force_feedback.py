"""Force feedback: the follower's external joint torque, scaled to the leader's servos, pushes the operator back.

tau = fade(age) * mu_f * K_fp * tau_ext - K_fd * dq. K_fp is per joint the ratio of the leader's torque limit to
the follower's (a 3 N·m servo renders an 87 N·m Panda joint's contact at 3/87 scale). `fade` goes linearly from 1
to 0 as the follower state ages from `stale_after_s` to `stale_after_s + fade_s`, so a follower that stops
reporting (a dropped link, a stalled process) cannot leave a stale push on the operator's hand.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from factr_api.errors import ConfigError
from factr_api.interfaces import TorqueContext, TorqueTerm
from factr_leader.per_joint import per_joint
from factr_leader.term_configs import ForceFeedbackConfig


def staleness_fade(age: float, stale_after_s: float, fade_s: float) -> float:
    """1 while `age` <= stale_after_s, then linearly to 0 over fade_s; 0 for an unknown (inf/NaN) age."""
    if not np.isfinite(age):
        return 0.0
    if age <= stale_after_s:
        return 1.0
    return max(0.0, 1.0 - (age - stale_after_s) / fade_s)


class ForceFeedbackTerm(TorqueTerm):
    uses_follower = True  # the safety supervisor fades this term out when the follower goes stale
    type_name = "force_feedback"
    Config = ForceFeedbackConfig

    def __init__(self, config: ForceFeedbackConfig):
        self.config = config
        self.k_fp: Optional[np.ndarray] = None
        self.k_fd: Optional[np.ndarray] = None
        self._scale: Optional[np.ndarray] = None  # mu_f * K_fp, precomputed

    def bind(self, leader, follower=None) -> None:
        dof = leader.dof
        if self.config.k_fp is not None:
            k_fp = per_joint(self.config.k_fp, dof, "force_feedback.k_fp")
        elif follower is not None:
            lead = np.asarray(leader.torque_limits, dtype=float)
            foll = np.asarray(follower.torque_limits, dtype=float)
            if lead.shape != foll.shape:
                raise ConfigError("torque_terms", f"force_feedback: leader has {lead.size} joints, follower "
                                                  f"{foll.size}; they must match")
            k_fp = lead / foll
        else:
            raise ConfigError("torque_terms", "force_feedback needs a follower (K_fp = leader / follower torque "
                                              "limits) or an explicit k_fp")
        self.k_fp = k_fp
        self.k_fd = per_joint(self.config.k_fd, dof, "force_feedback.k_fd")
        self._scale = self.config.mu_f * k_fp
        self._neg_kfd = -self.k_fd

    def compute(self, ctx: TorqueContext) -> np.ndarray:
        if self._scale is None:
            raise RuntimeError("force_feedback was not bound to a leader/follower (ControlLaw.bind)")
        tau = self._neg_kfd * ctx.dq
        follower = ctx.follower
        # A missing or corrupt (NaN) reading relays nothing: it must not poison the whole tick's torque (the NaN
        # guard would then drop gravity compensation too).
        if follower is not None and follower.tau_ext is not None and np.isfinite(follower.tau_ext).all():
            fade = staleness_fade(ctx.follower_age, self.config.stale_after_s, self.config.fade_s)
            if fade == 1.0:
                tau += self._scale * follower.tau_ext
            elif fade > 0.0:
                tau += (fade * self._scale) * follower.tau_ext
        return tau
