"""Config models and composition."""

from factr_api.config.base import FactrModel, PluginConfig
from factr_api.config.compose import apply_overrides, load_job, load_yaml, validate_job
from factr_api.config.job import JOB_NAMES, build_job_model

__all__ = [
    "JOB_NAMES",
    "FactrModel",
    "PluginConfig",
    "apply_overrides",
    "build_job_model",
    "load_job",
    "load_yaml",
    "validate_job",
]
