"""The hardware examples validate without hardware, and mistakes in them are reported with their YAML path."""

from pathlib import Path

import pytest

from factr_api.config import load_job
from factr_api.errors import ConfigError
from factr_api.plugins import make_plugin_manager

EXAMPLES = Path(__file__).resolve().parents[4] / "examples" / "hardware"


@pytest.fixture(scope="module")
def registry():
    reg = make_plugin_manager().registry
    missing = [(k, t) for k, t in [("leader", "dynamixel"), ("follower", "franka"), ("camera", "opencv"),
                                   ("torque_term", "gripper_feedback")] if not reg.has(k, t)]
    if missing:
        pytest.skip(f"plugins not installed: {missing}")
    return reg


def test_single_arm_example_validates(registry):
    job = load_job(EXAMPLES / "franka_dynamixel.yaml", registry)
    arm = job.arms[0]
    assert arm.follower.type == "franka" and arm.leader.type == "dynamixel"
    assert arm.follower.gripper.type == "dynamixel"
    assert [t.type for t in arm.torque_terms] == [
        "gravity", "null_space", "force_feedback", "friction", "joint_limits", "gripper_feedback"]
    assert [c.stereo_eye for c in job.cameras] == ["left", None]
    assert job.record.fps == 30


def test_bimanual_example_validates(registry):
    job = load_job(EXAMPLES / "bimanual_franka.yaml", registry)
    assert [a.name for a in job.arms] == ["left", "right"]
    assert {a.follower.robot_ip for a in job.arms} == {"172.16.0.2", "172.16.1.2"}
    assert job.arms[1].follower.collision.upper_torque[0] == 60


def test_a_wrong_follower_field_names_its_path(registry):
    with pytest.raises(ConfigError) as err:
        load_job(EXAMPLES / "franka_dynamixel.yaml", registry, ["arms.0.follower.stiffness=[1, 2]"])
    assert "arms.0.follower" in str(err.value) and "stiffness" in str(err.value)
