"""A whole train job with a bad curriculum gives one clear message naming the YAML path (exit code 2)."""

import pytest

from factr_api.config import validate_job
from factr_api.errors import ConfigError
from factr_api.plugins import make_plugin_manager
from factr_curriculum import plugin

act_plugin = pytest.importorskip("factr_act.plugin", reason="the train section needs a policy type")


@pytest.fixture(scope="module")
def registry():
    return make_plugin_manager(plugins=[plugin, act_plugin], autoload=False).registry


def job(curriculum):
    return {"job": "train", "train": {"policy": {"type": "act", "preset": "cpu"}, "dataset": "data/x",
                                      "curriculum": curriculum}}


def test_a_good_curriculum_composes(registry):
    cfg = validate_job(job({"operator": {"type": "downsample", "space": "pixel"},
                            "scheduler": {"type": "step", "d_steps": 5, "warmup_steps": 100}}), registry)
    assert cfg.train.curriculum.operator.type == "downsample"
    assert cfg.train.curriculum.scheduler.d_steps == 5


@pytest.mark.parametrize("curriculum, path, words", [
    ({"operator": {"type": "blur", "space": "pixel", "axis": "tokens"}, "scheduler": {"type": "linear"}},
     "train.curriculum.operator", "axis applies only to space: latent"),
    ({"operator": {"type": "blur"}, "scheduler": {"type": "cosine", "sigma0": 1, "sigma_final": 2}},
     "train.curriculum.scheduler", "must not exceed sigma0"),
    ({"operator": {"type": "blur"}, "scheduler": {"type": "adaptive", "patience": 2}},
     "train.curriculum.scheduler", "patience only applies to signal: val_loss"),
    ({"operator": {"type": "blurr"}, "scheduler": {"type": "linear"}},
     "train.curriculum.operator", "Available curriculum_operator types: 'blur'"),
])
def test_bad_curricula_name_the_path_and_the_fix(registry, curriculum, path, words):
    with pytest.raises(ConfigError) as err:
        validate_job(job(curriculum), registry)
    assert path in str(err.value) and words in str(err.value)
    assert err.value.exit_code == 2
