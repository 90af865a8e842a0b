"""Config composition: YAML + overrides + validation, and the error message for each kind of bad input."""

from __future__ import annotations

import sys
import types

import pytest

from factr_api.config import apply_overrides, load_job, validate_job
from factr_api.errors import ConfigError
from factr_api.plugins import make_plugin_manager
from tests.core.plugin_sources import GOOD_FOLLOWER


@pytest.fixture
def registry():
    mod = types.ModuleType("fixture_cfg_plugin")
    sys.modules[mod.__name__] = mod
    exec(compile(GOOD_FOLLOWER.format(type_name="fixture_arm"), mod.__name__, "exec", dont_inherit=True),
         mod.__dict__)
    return make_plugin_manager(plugins=[mod], autoload=False).registry


def _write(tmp_path, text: str):
    path = tmp_path / "job.yaml"
    path.write_text(text)
    return path


GOOD = """
job: teleop
arms:
  - name: main
    follower: {type: fixture_arm, rest: [0.1, 0.2, 0.3]}
teleop: {rate_hz: 500}
"""


def _error(tmp_path, registry, text, overrides=()):
    with pytest.raises(ConfigError) as info:
        load_job(_write(tmp_path, text), registry, overrides)
    return str(info.value)


def test_good_config_validates(tmp_path, registry):
    job = load_job(_write(tmp_path, GOOD), registry)
    assert job.stages == ["teleop"]
    assert job.arms[0].follower.rest == [0.1, 0.2, 0.3]
    assert job.teleop.rate_hz == 500


def test_overrides_reach_nested_fields_and_list_items(tmp_path, registry):
    job = load_job(_write(tmp_path, GOOD), registry,
                   ["teleop.rate_hz=1000", "arms.0.follower.rest=[0, 0, 1]", "seed=7"])
    assert job.teleop.rate_hz == 1000
    assert job.arms[0].follower.rest == [0, 0, 1]
    assert job.seed == 7


def test_override_errors_name_the_key():
    with pytest.raises(ConfigError, match="arms.5"):
        apply_overrides({"arms": [{}]}, ["arms.5.name=x"])
    with pytest.raises(ConfigError, match="key.path=value"):
        apply_overrides({}, ["no_equals_sign"])


def test_malformed_yaml_names_line(tmp_path, registry):
    msg = _error(tmp_path, registry, "job: teleop\narms: [\n  {follower: }\n  - oops")
    assert "not valid YAML" in msg and "line" in msg


def test_missing_file(tmp_path, registry):
    with pytest.raises(ConfigError, match="does not exist"):
        load_job(tmp_path / "nope.yaml", registry)


def test_unknown_type_lists_choices_and_provider(tmp_path, registry):
    msg = _error(tmp_path, registry, GOOD.replace("type: fixture_arm", "type: franka_typo"))
    assert "arms.0.follower" in msg
    assert "unknown follower type 'franka_typo'" in msg
    assert "'fixture_arm' (fixture_cfg_plugin)" in msg


def test_extra_field_is_rejected_with_its_path(tmp_path, registry):
    msg = _error(tmp_path, registry, GOOD.replace("rest:", "speed: 3, rest:"))
    assert "arms.0.follower.speed" in msg and "unexpected field" in msg


def test_missing_required_field(tmp_path, registry):
    msg = _error(tmp_path, registry, "arms: []\n")
    assert "job: required field is missing" in msg


def test_wrong_length_per_joint_field(tmp_path, registry):
    msg = _error(tmp_path, registry, GOOD.replace("[0.1, 0.2, 0.3]", "[0.1, 0.2]"))
    assert "rest has 2 values but the arm has 3 joints" in msg


def test_wrong_value_type_names_the_path(tmp_path, registry):
    msg = _error(tmp_path, registry, GOOD.replace("rate_hz: 500", "rate_hz: fast"))
    assert "teleop.rate_hz" in msg


def test_out_of_range_value(tmp_path, registry):
    msg = _error(tmp_path, registry, GOOD.replace("rate_hz: 500", "rate_hz: 5"))
    assert "teleop.rate_hz" in msg and "greater than or equal to 50" in msg


def test_stage_needs_its_section(tmp_path, registry):
    msg = _error(tmp_path, registry, GOOD.replace("job: teleop", "job: record"))
    assert "job 'record' needs a 'record:' section" in msg


def test_kind_without_plugins_says_so(registry):
    with pytest.raises(ConfigError) as info:
        validate_job({"job": "eval", "task": {"type": "pivot"}, "eval": {"checkpoint": "x.pt"}}, registry)
    assert "No task plugin is installed" in str(info.value)


def test_top_level_must_be_mapping(tmp_path, registry):
    msg = _error(tmp_path, registry, "- just\n- a list\n")
    assert "mapping at the top level" in msg
