"""The shipped conformance suites: the simulated leader (both modes), every torque term, the registration."""

import numpy as np
import pytest

from factr_api.testing.conformance import (
    LeaderConformance,
    OperatorDrivenLeaderConformance,
    RegistrationConformance,
    TorqueTermConformance,
)
from factr_leader import plugin
from factr_leader.model.dynamics import PinocchioDynamics
from factr_leader.sim.leader import SimLeader
from factr_leader.terms.force_feedback import ForceFeedbackTerm
from factr_leader.terms.friction import FrictionTerm
from factr_leader.terms.gravity import GravityTerm
from factr_leader.terms.gripper_feedback import GripperFeedbackTerm
from factr_leader.terms.joint_limits import JointLimitsTerm
from factr_leader.terms.null_space import NullSpaceTerm
from factr_leader.testing import PandaLimits

_LEADER = None


def _bound(term):
    global _LEADER
    if _LEADER is None:
        _LEADER = SimLeader(SimLeader.Config())
    term.bind(_LEADER, PandaLimits())
    return term


class TestSimLeaderDynamic(LeaderConformance):
    def make(self):
        return SimLeader(SimLeader.Config(mode="dynamic"))


class TestSimLeaderKinematic(LeaderConformance):
    def make(self):
        return SimLeader(SimLeader.Config(mode="kinematic"))


class _TermSuite(TorqueTermConformance):
    def dynamics(self):
        return PinocchioDynamics()


class TestGravityTerm(_TermSuite):
    def make(self):
        return _bound(GravityTerm(GravityTerm.Config()))


class TestNullSpaceTerm(_TermSuite):
    def make(self):
        return _bound(NullSpaceTerm(NullSpaceTerm.Config()))


class TestNullSpaceDynamicTerm(_TermSuite):
    def make(self):
        return _bound(NullSpaceTerm(NullSpaceTerm.Config(projector="dynamic")))


class TestForceFeedbackTerm(_TermSuite):
    def make(self):
        return _bound(ForceFeedbackTerm(ForceFeedbackTerm.Config()))


class TestFrictionTerm(_TermSuite):
    def make(self):
        return _bound(FrictionTerm(FrictionTerm.Config()))


class TestJointLimitsTerm(_TermSuite):
    def make(self):
        return _bound(JointLimitsTerm(JointLimitsTerm.Config()))


class TestGripperFeedbackTerm(_TermSuite):
    def make(self):
        return _bound(GripperFeedbackTerm(GripperFeedbackTerm.Config()))


class TestRegistration(RegistrationConformance):
    plugin_module = plugin
    expected = {
        ("leader", "sim"),
        ("torque_term", "gravity"),
        ("torque_term", "null_space"),
        ("torque_term", "force_feedback"),
        ("torque_term", "friction"),
        ("torque_term", "joint_limits"),
        ("torque_term", "gripper_feedback"),
    }


def test_registration_is_lazy():
    import subprocess
    import sys

    code = ("import sys; import factr_leader.plugin; "
            "bad = [m for m in ('mujoco', 'pinocchio') if m in sys.modules]; print(bad); sys.exit(1 if bad else 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


class TestSimLeaderOperatorDrivenDynamic(OperatorDrivenLeaderConformance):
    def make(self):
        return SimLeader(SimLeader.Config(mode="dynamic"))


class TestSimLeaderOperatorDrivenKinematic(OperatorDrivenLeaderConformance):
    tolerance = 1e-12

    def make(self):
        return SimLeader(SimLeader.Config(mode="kinematic"))
