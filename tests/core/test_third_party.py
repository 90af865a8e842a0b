"""An outside distribution adds an arm: installed it appears, uninstalled it is gone, broken it is reported while
everything else keeps working.

The example plugin (examples/third_party_arm) is copied under a new distribution name and new type names, so the
test is independent of whether the example itself is installed in this environment, and installed for real with
pip into a private folder; uninstalling removes what pip installed.
"""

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
RENAMES = [  # order matters: the package name contains the type name
    ("factr_toy_arm", "factr_outside_arm"),
    ("factr-toy-arm", "factr-outside-arm"),
    ('"toy_arm"', '"outside_arm"'),
    ('"toy_leader"', '"outside_leader"'),
    ("type: toy_arm", "type: outside_arm"),
    ("type: toy_leader", "type: outside_leader"),
]


def _renamed_copy(dest: Path) -> Path:
    src = dest / "outside_arm"
    shutil.copytree(EXAMPLE, src, ignore=shutil.ignore_patterns("*.egg-info", "__pycache__", "build", "tests"))
    (src / "factr_toy_arm").rename(src / "factr_outside_arm")
    for path in src.rglob("*"):
        if path.suffix in (".py", ".toml", ".yaml"):
            text = path.read_text()
            for old, new in RENAMES:
                text = text.replace(old, new)
            path.write_text(text)
    return src


@pytest.fixture
def site(tmp_path):
    site = tmp_path / "site"
    src = _renamed_copy(tmp_path)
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


def _config(site: Path, tmp_path: Path) -> Path:
    text = (EXAMPLE / "teleop_wall.yaml").read_text()
    for old, new in RENAMES:
        text = text.replace(old, new)
    path = tmp_path / "outside_wall.yaml"
    path.write_text(text)
    return path


def test_install_run_uninstall(site, tmp_path):
    rows = _types(factr("plugins", "--json", site=site))
    assert rows[("follower", "outside_arm")]["distribution"] == "factr-outside-arm"
    assert rows[("leader", "outside_leader")]["error"] is None
    config = _config(site, tmp_path)
    out = factr("validate", str(config), site=site)
    assert out.returncode == 0, out.stderr
    out = factr("compose", str(config), "--set", f"output_dir={tmp_path / 'run'}", site=site)
    assert out.returncode == 0, out.stderr
    # uninstall: remove exactly what pip installed (the package and its dist-info)
    for path in list(site.iterdir()):
        shutil.rmtree(path) if path.is_dir() else path.unlink()
    rows = _types(factr("plugins", "--json", site=site))
    assert ("follower", "outside_arm") not in rows
    out = factr("validate", str(config), site=site)
    assert out.returncode == 2 and "unknown follower type 'outside_arm'" in out.stderr


def test_broken_plugin_is_listed_with_error_and_others_still_work(site, tmp_path):
    baseline = json.loads(factr("plugins", "--json").stdout)
    (site / "factr_outside_arm" / "plugin.py").write_text("import factr_outside_dependency_gone\n")
    rows = json.loads(factr("plugins", "--json", site=site).stdout)
    failures = [r for r in rows if r["error"] and r["distribution"] == "factr-outside-arm"]
    assert len(failures) == 1 and "factr_outside_dependency_gone" in failures[0]["error"]
    # every other plugin is exactly as it was without the broken one
    assert [r for r in rows if r["distribution"] != "factr-outside-arm"] == baseline
    out = factr("validate", str(_config(site, tmp_path)), site=site)
    assert out.returncode == 2
    assert "factr-outside-arm" in out.stderr and "failed to load" in out.stderr and "Traceback" not in out.stderr
