"""Entry-point module: registers the FACTR control-law terms and the simulated leader, lazily (no pinocchio or
MuJoCo import until a job builds one)."""

from factr_api.plugins import hookimpl
from factr_leader.sim_config import SimLeaderConfig
from factr_leader.term_configs import (
    ForceFeedbackConfig,
    FrictionConfig,
    GravityConfig,
    GripperFeedbackConfig,
    JointLimitsConfig,
    NullSpaceConfig,
)

TERMS = {
    "factr_leader.terms.gravity:GravityTerm": GravityConfig,
    "factr_leader.terms.null_space:NullSpaceTerm": NullSpaceConfig,
    "factr_leader.terms.force_feedback:ForceFeedbackTerm": ForceFeedbackConfig,
    "factr_leader.terms.friction:FrictionTerm": FrictionConfig,
    "factr_leader.terms.joint_limits:JointLimitsTerm": JointLimitsConfig,
    "factr_leader.terms.gripper_feedback:GripperFeedbackTerm": GripperFeedbackConfig,
}


@hookimpl
def factr_register_torque_terms(register):
    for target, config_cls in TERMS.items():
        register(target, config_cls=config_cls)


@hookimpl
def factr_register_leaders(register):
    register("factr_leader.sim.leader:SimLeader", config_cls=SimLeaderConfig)
