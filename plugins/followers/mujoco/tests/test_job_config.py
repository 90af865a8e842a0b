"""Bad user input through the job config: one clear error naming the YAML path."""

import pytest

from factr_api.config import validate_job
from factr_api.errors import ConfigError
from factr_api.plugins import make_plugin_manager
from factr_api.runtime.build import build_rig


@pytest.fixture(scope="module")
def registry():
    return make_plugin_manager().registry


def job(**over):
    data = {"job": "teleop", "task": {"type": "pivot"},
            "arms": [{"name": "arm", "follower": {"type": "mujoco", "arm": "panda"}}],
            "cameras": [{"type": "mujoco", "name": "front", "width": 96, "height": 96}]}
    data.update(over)
    return data


def test_a_good_job_builds_and_renders(registry):
    rig = build_rig(validate_job(job(), registry), registry, with_leaders=False)
    try:
        rig.arms[0].follower.connect()
        assert rig.cameras[0].read().image.shape == (96, 96, 3)
        assert rig.task.type_name == "pivot" and rig.arms[0].follower.sim_world.task is rig.task
    finally:
        rig.close()


def test_unknown_arm_names_the_field(registry):
    with pytest.raises(ConfigError) as err:
        validate_job(job(arms=[{"name": "arm", "follower": {"type": "mujoco", "arm": "ur5"}}]), registry)
    assert "arms.0.follower.arm" in str(err.value) and "panda" in str(err.value)


def test_bad_object_variant_names_the_field(registry):
    bad = {"type": "pivot", "objects": {"mine": [{"name": "x", "size": [0.05, 0.0, 0.02]}]}}
    with pytest.raises(ConfigError) as err:
        validate_job(job(task=bad), registry)
    assert "task.objects.mine.0.size" in str(err.value) and "> 0" in str(err.value)
    off = {"type": "pivot", "object_y": 0.86, "objects": {"mine": [{"name": "x", "size": [0.07, 0.04, 0.02]}]}}
    with pytest.raises(ConfigError, match="off the table"):
        validate_job(job(task=off), registry)


def test_unknown_camera_names_the_field(registry):
    cfg = validate_job(job(cameras=[{"type": "mujoco", "name": "ceiling"}]), registry)
    with pytest.raises(ConfigError) as err:
        build_rig(cfg, registry, with_leaders=False)
    assert err.value.path == "cameras.0.name" and "front" in err.value.message


def test_too_many_arms_for_the_task_names_the_arms(registry):
    two = [{"name": n, "follower": {"type": "mujoco"}} for n in ("a", "b")]
    cfg = validate_job(job(arms=two), registry)
    with pytest.raises(ConfigError) as err:
        build_rig(cfg, registry, with_leaders=False)
    assert err.value.path == "arms" and "1 arm" in err.value.message
