"""Conformance suite for torque terms."""

from __future__ import annotations

import numpy as np

from factr_api.interfaces import TorqueContext, TorqueTerm
from factr_api.types import FollowerState, LeaderState


class TorqueTermConformance:
    """Implement `make()` (the term, already bound if it needs devices) and optionally `dynamics()`."""

    dof: int = 7

    def make(self) -> TorqueTerm:  # pragma: no cover
        raise NotImplementedError

    def dynamics(self):
        return None

    def _ctx(self, rng) -> TorqueContext:
        q = rng.uniform(-1, 1, self.dof)
        leader = LeaderState(t=0.0, q=q, dq=rng.normal(0, 0.3, self.dof), gripper=0.5)
        follower = FollowerState(t=0.0, q=q, dq=np.zeros(self.dof), tau_ext=rng.normal(0, 2, self.dof),
                                 gripper=0.5, gripper_current=0.2)
        return TorqueContext(t=0.0, dt=0.002, leader=leader, follower=follower, follower_age=0.0,
                             dynamics=self.dynamics())

    def test_output_shape_and_finite(self):
        term = self.make()
        term.reset()
        rng = np.random.default_rng(0)
        for _ in range(20):
            out = term.compute(self._ctx(rng))
            if term.target == "joints":
                out = np.asarray(out)
                assert out.shape == (self.dof,)
                assert np.all(np.isfinite(out))
            else:
                assert np.isfinite(float(out))
