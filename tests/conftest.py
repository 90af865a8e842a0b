"""Fixtures shared by the cross-plugin tests."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import pytest


@pytest.fixture
def site_dir(tmp_path, monkeypatch):
    """A folder on sys.path where tests 'install' distributions by writing what pip writes: the package and a
    .dist-info with METADATA and entry_points.txt. importlib.metadata discovers them exactly as installed ones."""
    site = tmp_path / "site"
    site.mkdir()
    monkeypatch.syspath_prepend(str(site))
    yield site
    for name in list(sys.modules):
        if name.startswith("factr_fixture_"):
            del sys.modules[name]


def write_distribution(site: Path, dist: str, module: str, source: str, entry_name: str | None = None,
                       requires: list[str] = (), version: str = "0.1.0") -> None:
    (site / f"{module}.py").write_text(textwrap.dedent(source))
    info = site / f"{dist.replace('-', '_')}-{version}.dist-info"
    info.mkdir()
    meta = [f"Metadata-Version: 2.1", f"Name: {dist}", f"Version: {version}"]
    meta += [f"Requires-Dist: {r}" for r in requires]
    (info / "METADATA").write_text("\n".join(meta) + "\n")
    (info / "entry_points.txt").write_text(f"[factr]\n{entry_name or module} = {module}\n")
