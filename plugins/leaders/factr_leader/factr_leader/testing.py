"""Test helpers shipped with the plugin: a haptic loop over a (simulated) leader, and the Panda's published limits
for binding terms without a follower plugin."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from factr_api.control_law import ControlLaw
from factr_api.interfaces import TorqueContext
from factr_api.types import FollowerState

PANDA_TORQUE_LIMITS = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
PANDA_LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
PANDA_UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])


@dataclass
class PandaLimits:
    """The limits a term reads from its follower in bind(): the Franka Panda's datasheet values."""

    dof: int = 7
    torque_limits: np.ndarray = field(default_factory=lambda: PANDA_TORQUE_LIMITS.copy())
    joint_lower: np.ndarray = field(default_factory=lambda: PANDA_LOWER.copy())
    joint_upper: np.ndarray = field(default_factory=lambda: PANDA_UPPER.copy())


def run_loop(leader, terms, seconds: float, rate_hz: float = 500.0, follower=None,
             follower_state: Optional[Callable[[float, object], Optional[FollowerState]]] = None,
             follower_age: float = 0.0, on_tick: Optional[Callable] = None):
    """The haptic loop: read the leader, sum the terms on one shared context, write the torque, advance.
    Returns per-tick logs (t, q, tau, hand_torque)."""
    law = ControlLaw(terms, leader.dof)
    law.bind(leader, follower if follower is not None else PandaLimits())
    law.reset()
    dt = 1.0 / rate_hz
    log = {"t": [], "q": [], "dq": [], "tau": [], "hand": [], "gripper": []}
    for _ in range(int(round(seconds * rate_hz))):
        s = leader.read()
        fs = follower_state(s.t, s) if follower_state is not None else None
        ctx = TorqueContext(t=s.t, dt=dt, leader=s, follower=fs, follower_age=follower_age,
                            dynamics=leader.dynamics)
        out = law.compute(ctx)
        sent = leader.write_torque(out.tau, out.gripper if any(t.target == "gripper" for t in terms) else None)
        if on_tick is not None:
            on_tick(s, out)
        leader.advance(dt)
        log["t"].append(s.t)
        log["q"].append(s.q)
        log["dq"].append(s.dq)
        log["tau"].append(sent)
        log["hand"].append(leader.hand_torque)
        log["gripper"].append(s.gripper)
    return {k: np.asarray(v) for k, v in log.items()}
