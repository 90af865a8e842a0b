"""Bad input in a job: one clear message naming the YAML path, before anything is built."""

import types
from typing import Literal

import pytest

from factr_api.config import PluginConfig
from factr_api.config.compose import validate_job
from factr_api.errors import ConfigError
from factr_api.interfaces import Follower
from factr_api.plugins import hookimpl, make_plugin_manager
from factr_leader import plugin


class SevenJointFollowerConfig(PluginConfig):
    """A 7-joint follower config, so the job knows the arm's joint count."""

    type: Literal["seven"] = "seven"

    def declared_dof(self) -> int:
        return 7


def _registry():
    follower_module = types.ModuleType("seven_follower")

    @hookimpl
    def factr_register_followers(register):
        register("seven_follower:Seven", config_cls=SevenJointFollowerConfig)

    follower_module.factr_register_followers = factr_register_followers
    return make_plugin_manager(plugins=[plugin, follower_module], autoload=False).registry


def _job(**arm):
    base = {"name": "arm", "leader": {"type": "sim"}, "follower": {"type": "seven"}}
    base.update(arm)
    return {"job": "teleop", "arms": [base]}


def test_a_valid_job_with_every_term_composes():
    job = validate_job(_job(torque_terms=[{"type": t} for t in (
        "gravity", "null_space", "force_feedback", "friction", "joint_limits", "gripper_feedback")]), _registry())
    assert [t.type for t in job.arms[0].torque_terms][0] == "gravity"
    assert job.arms[0].leader.mode == "dynamic"


@pytest.mark.parametrize("term, message", [
    ({"type": "null_space", "q_rest": [0.0] * 6}, "torque_terms.0 (null_space): q_rest has 6 values but the arm has 7"),
    ({"type": "friction", "mu_c": [0.01] * 5}, "torque_terms.0 (friction): mu_c has 5 values but the arm has 7"),
    ({"type": "force_feedback", "k_fp": [0.1, 0.2]}, "k_fp has 2 values"),
    ({"type": "gravity", "gain": -1}, "arms.0.torque_terms.0.gain"),
    ({"type": "gripper_feedback", "alpha": 0}, "alpha"),
    ({"type": "joint_limits", "margn": 0.1}, "unexpected field 'margn'"),
])
def test_bad_term_configs_name_the_path(term, message):
    with pytest.raises(ConfigError) as err:
        validate_job(_job(torque_terms=[term]), _registry())
    assert message in str(err.value)


def test_bad_leader_configs_name_the_path():
    with pytest.raises(ConfigError, match="mode"):
        validate_job(_job(leader={"type": "sim", "mode": "fast"}), _registry())
    with pytest.raises(ConfigError, match="leader has 6 joints but follower has 7"):
        validate_job(_job(leader={"type": "sim", "initial_q": [0.0] * 6}), _registry())
    with pytest.raises(ConfigError, match="hand.stiffness has 3 values"):
        validate_job(_job(leader={"type": "sim", "hand": {"stiffness": [1.0, 2.0, 3.0]}}), _registry())


def test_a_missing_urdf_fails_when_the_leader_is_built_with_its_config_path():
    from factr_leader.sim.leader import SimLeader

    with pytest.raises(ConfigError, match="urdf: URDF file '/no/such.urdf' does not exist"):
        SimLeader(SimLeader.Config(urdf="/no/such.urdf"))


def test_model_based_terms_refuse_a_leader_without_a_model():
    from factr_leader.terms.gravity import GravityTerm
    from factr_leader.terms.null_space import NullSpaceTerm

    class NoModelLeader:
        type_name = "no_model"
        dof = 7
        dynamics = None

    for term in (GravityTerm(GravityTerm.Config()), NullSpaceTerm(NullSpaceTerm.Config())):
        with pytest.raises(ConfigError, match="needs a leader with a rigid-body model"):
            term.bind(NoModelLeader())
