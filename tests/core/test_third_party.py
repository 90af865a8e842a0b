"""An outside distribution adds an arm: installed it appears, uninstalled it is gone, broken it is reported while
everything else keeps working. The example plugin is installed for real with pip into a private folder."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "third_party_arm"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    site = tmp_path_factory.mktemp("toy_site")
    build = tmp_path_factory.mktemp("toy_src")
    src = build / "third_party_arm"
    shutil.copytree(EXAMPLE, src, ignore=shutil.ignore_patterns("*.egg-info", "__pycache__", "build"))
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                    "--target", str(site), str(src)], check=True, capture_output=True, timeout=300)
    return site


def factr(*args, site=None):
    env = dict(os.environ)
    if site is not None:
        env["PYTHONPATH"] = str(site) + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-m", "factr_api.cli.app", *args], capture_output=True, text=True,
                          env=env, cwd=REPO, timeout=300)


def _types(out):
    assert out.returncode == 0, out.stderr
    return {(r["kind"], r["type"]): r for r in json.loads(out.stdout)}


def test_installed_plugin_is_listed_with_its_distribution(installed):
    rows = _types(factr("plugins", "--json", site=installed))
    assert rows[("follower", "toy_arm")]["distribution"] == "factr-toy-arm"
    assert rows[("leader", "toy_leader")]["error"] is None


def _toy_arm_in_environment() -> bool:
    from importlib import metadata

    try:
        metadata.distribution("factr-toy-arm")
        return True
    except metadata.PackageNotFoundError:
        return False


@pytest.mark.skipif(_toy_arm_in_environment(), reason="factr-toy-arm is installed in this environment itself")
def test_not_installed_means_not_listed_and_config_rejected():
    rows = _types(factr("plugins", "--json"))
    assert ("follower", "toy_arm") not in rows
    out = factr("validate", str(EXAMPLE / "teleop_wall.yaml"))
    assert out.returncode == 2 and "unknown follower type 'toy_arm'" in out.stderr


def test_config_using_the_plugin_validates_and_runs(installed, tmp_path):
    out = factr("validate", str(EXAMPLE / "teleop_wall.yaml"), site=installed)
    assert out.returncode == 0, out.stderr
    out = factr("compose", str(EXAMPLE / "teleop_wall.yaml"), "--set", f"output_dir={tmp_path}", site=installed)
    assert out.returncode == 0, out.stderr


def test_broken_plugin_is_listed_with_error_and_others_still_work(installed, tmp_path):
    broken = tmp_path / "site"
    shutil.copytree(installed, broken)
    (broken / "factr_toy_arm" / "plugin.py").write_text("import factr_toy_dependency_gone\n")
    rows = json.loads(factr("plugins", "--json", site=broken).stdout)
    failures = [r for r in rows if r["error"]]
    assert len(failures) == 1 and failures[0]["distribution"] == "factr-toy-arm"
    assert "factr_toy_dependency_gone" in failures[0]["error"]
    assert all(r["error"] is None for r in rows if r["distribution"] != "factr-toy-arm")
    out = factr("validate", str(EXAMPLE / "teleop_wall.yaml"), site=broken)
    assert out.returncode == 2
    assert "factr-toy-arm" in out.stderr and "failed to load" in out.stderr and "Traceback" not in out.stderr
