"""YAML-shaped curriculum configs through factr's plugin slots (the train section uses the same slots)."""

import pydantic
import pytest
import yaml

from factr_api.config.slots import Slots
from factr_api.plugins import make_plugin_manager
from factr_curriculum import plugin
from factr_curriculum.config import AdaptiveSchedulerConfig, BlurOperatorConfig, DownsampleOperatorConfig


@pytest.fixture(scope="module")
def slots():
    return Slots(make_plugin_manager(plugins=[plugin], autoload=False).registry)


def parse(slots, kind, text):
    return pydantic.TypeAdapter(slots.of(kind)).validate_python(yaml.safe_load(text))


def test_operator_yaml_picks_the_type_and_space(slots):
    op = parse(slots, "curriculum_operator", "{type: downsample, space: pixel}")
    assert isinstance(op, DownsampleOperatorConfig) and op.space == "pixel" and op.axis is None
    op = parse(slots, "curriculum_operator", "{type: blur, space: latent, axis: tokens, padding: replicate}")
    assert isinstance(op, BlurOperatorConfig) and op.latent_axis == "tokens"


def test_scheduler_yaml(slots):
    s = parse(slots, "curriculum_scheduler", "{type: adaptive, signal: val_loss, patience: 5, sigma0: 8}")
    assert isinstance(s, AdaptiveSchedulerConfig) and s.patience == 5 and s.sigma0 == 8.0


@pytest.mark.parametrize("text, words", [
    ("{type: blur, space: pixel, axis: tokens}", "axis applies only to space: latent"),
    ("{type: blur, space: voxel}", "'pixel' or 'latent'"),
    ("{type: blur, space: latent, axis: channels}", "'tokens' or 'features'"),
    ("{type: gaussian}", "unknown curriculum_operator type 'gaussian'"),
])
def test_bad_operator_yaml_says_what_is_valid(slots, text, words):
    with pytest.raises(pydantic.ValidationError, match=words):
        parse(slots, "curriculum_operator", text)


def test_unknown_scheduler_lists_the_choices(slots):
    with pytest.raises(pydantic.ValidationError) as err:
        parse(slots, "curriculum_scheduler", "{type: polynomial}")
    for name in ("constant", "linear", "cosine", "exponential", "step", "adaptive"):
        assert f"'{name}'" in str(err.value)
