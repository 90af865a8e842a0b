"""The `factr` command as a user meets it: exit codes, one-paragraph errors, no tracebacks, JSON contracts."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def factr(*args, env_extra=None, cwd=None):
    env = dict(os.environ, **(env_extra or {}))
    return subprocess.run([sys.executable, "-m", "factr_api.cli.app", *args], capture_output=True, text=True,
                          env=env, cwd=cwd or REPO, timeout=120)


def test_plugins_json_contract():
    out = factr("plugins", "--json")
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)
    assert isinstance(rows, list)
    kinds = {"leader", "follower", "torque_term", "torque_source", "camera", "vision_encoder", "policy",
             "curriculum_operator", "curriculum_scheduler", "task"}
    for row in rows:
        assert set(row) == {"kind", "type", "distribution", "version", "error"}
        assert row["kind"] in kinds or row["error"] is not None


def test_every_installed_plugin_loads_without_error():
    """The README's setup installs every plugin of this repository; none may fail to load."""
    rows = json.loads(factr("plugins", "--json").stdout)
    broken = [r for r in rows if r["error"] is not None]
    assert not broken, broken


def test_validate_bad_config_exits_2_with_one_message_and_no_traceback(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("job: teleop\narms:\n  - follower: {type: no_such_arm}\n")
    out = factr("validate", str(bad))
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert "arms.0.follower" in out.stderr and "unknown follower type 'no_such_arm'" in out.stderr


def test_debug_flag_shows_the_traceback(tmp_path):
    out = factr("--debug", "validate", str(tmp_path / "missing.yaml"))
    assert out.returncode == 2
    assert "Traceback" in out.stderr and "does not exist" in out.stderr


def test_schema_is_json_schema():
    out = factr("schema")
    assert out.returncode == 0, out.stderr
    schema = json.loads(out.stdout)
    assert schema["type"] == "object" and "job" in schema["properties"] and "arms" in schema["properties"]


def test_usage_error_is_not_a_traceback():
    out = factr("validate")
    assert out.returncode == 2 and "Traceback" not in out.stderr


EXAMPLES = sorted(p for p in (REPO / "examples").rglob("*.yaml") if "third_party_arm" not in p.parts)


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda p: str(p.relative_to(REPO / "examples")))
def test_every_example_validates(example):
    out = factr("validate", str(example))
    assert out.returncode == 0, out.stderr
