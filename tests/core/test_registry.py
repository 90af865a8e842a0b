"""Registration rules: interface checks, duplicates naming both distributions, lazy imports, load failures."""

from __future__ import annotations

import sys
import types

import pytest

from factr_api.errors import ConfigError, PluginLoadError
from factr_api.plugins import hookimpl, make_plugin_manager
from tests.conftest import write_distribution
from tests.core.plugin_sources import BROKEN_MISSING_DEP, GOOD_FOLLOWER


def _module(name: str, source: str) -> types.ModuleType:
    mod = types.ModuleType(name)
    sys.modules[name] = mod  # pydantic resolves annotations through the module
    exec(compile(source, name, "exec", dont_inherit=True), mod.__dict__)
    return mod


def test_explicit_plugin_registers_with_origin():
    mod = _module("fixture_good", GOOD_FOLLOWER.format(type_name="fixture_arm"))
    reg = make_plugin_manager(plugins=[mod], autoload=False).registry
    entry = reg.get("follower", "fixture_arm")
    assert entry.cls.__name__ == "FixtureArm"
    assert entry.distribution == "fixture_good"
    assert not reg.failures


def test_class_not_implementing_the_interface_is_rejected():
    class NotAnArm:
        type_name = "nope"

    class Plugin:
        @staticmethod
        @hookimpl
        def factr_register_followers(register):
            register(NotAnArm)

    plugin = Plugin()
    reg = make_plugin_manager(plugins=[plugin], autoload=False).registry
    assert not reg.has("follower", "nope")
    assert "does not subclass Follower" in reg.failures[0].error


def test_config_type_literal_must_match_type_name():
    src = GOOD_FOLLOWER.format(type_name="fixture_arm").replace('type_name = "fixture_arm"', 'type_name = "other"')
    reg = make_plugin_manager(plugins=[_module("fixture_mismatch", src)], autoload=False).registry
    assert not reg.all()
    assert "Literal['other']" in reg.failures[0].error


def test_duplicate_type_names_both_distributions(site_dir):
    write_distribution(site_dir, "factr-one", "factr_fixture_one", GOOD_FOLLOWER.format(type_name="twin"))
    write_distribution(site_dir, "factr-two", "factr_fixture_two", GOOD_FOLLOWER.format(type_name="twin"))
    reg = make_plugin_manager(only=["factr-one", "factr-two"]).registry
    assert reg.get("follower", "twin").distribution in ("factr-one", "factr-two")
    dup = [f for f in reg.failures if f.type_name == "twin"]
    assert len(dup) == 1
    assert "factr-one" in dup[0].error and "factr-two" in dup[0].error


def test_broken_distribution_is_recorded_and_others_still_load(site_dir):
    write_distribution(site_dir, "factr-good", "factr_fixture_good", GOOD_FOLLOWER.format(type_name="good_arm"))
    write_distribution(site_dir, "factr-broken-arm", "factr_fixture_broken", BROKEN_MISSING_DEP,
                       requires=['a_module_that_is_not_installed>=1; extra == "hw"'])
    reg = make_plugin_manager(only=["factr-good", "factr-broken-arm"]).registry
    assert reg.has("follower", "good_arm")
    (failure,) = reg.failures
    assert failure.distribution == "factr-broken-arm"
    assert "a_module_that_is_not_installed" in failure.error
    assert failure.fix == "pip install 'factr-broken-arm[hw]'"
    # fatal only when a config asks for one of its types: the message names distribution, error and fix
    with pytest.raises(PluginLoadError) as info:
        reg.get("follower", "broken_arm", "arms.0.follower")
    text = str(info.value)
    assert "factr-broken-arm" in text and "a_module_that_is_not_installed" in text and "[hw]" in text


def test_unknown_type_lists_available_types_and_providers(site_dir):
    write_distribution(site_dir, "factr-good", "factr_fixture_good", GOOD_FOLLOWER.format(type_name="good_arm"))
    reg = make_plugin_manager(only=["factr-good"]).registry
    with pytest.raises(ConfigError) as info:
        reg.get("follower", "nonexistent", "arms.0.follower")
    assert "arms.0.follower" in str(info.value)
    assert "'good_arm' (factr-good)" in str(info.value)


def test_autoload_switches(site_dir, monkeypatch):
    write_distribution(site_dir, "factr-good", "factr_fixture_good", GOOD_FOLLOWER.format(type_name="good_arm"))
    monkeypatch.setenv("FACTR_DISABLE_PLUGIN_AUTOLOAD", "1")
    assert not make_plugin_manager().registry.has("follower", "good_arm")
    monkeypatch.delenv("FACTR_DISABLE_PLUGIN_AUTOLOAD")
    monkeypatch.setenv("FACTR_LOAD_PLUGINS", "somebody-else")
    assert not make_plugin_manager().registry.has("follower", "good_arm")
    monkeypatch.setenv("FACTR_LOAD_PLUGINS", "somebody-else,factr-good")
    assert make_plugin_manager().registry.has("follower", "good_arm")


def test_entry_points_load_lazily(site_dir):
    write_distribution(site_dir, "factr-good", "factr_fixture_good", GOOD_FOLLOWER.format(type_name="good_arm"))
    manager = make_plugin_manager(only=["factr-good"])
    assert "factr_fixture_good" not in sys.modules  # building the manager imports nothing
    manager.registry
    assert "factr_fixture_good" in sys.modules


def test_lazy_class_registration_imports_on_first_use(site_dir):
    (site_dir / "factr_fixture_heavy.py").write_text(GOOD_FOLLOWER.format(type_name="heavy_arm").split("@hookimpl")[0])
    light = '''
from typing import Literal
from factr_api.config import PluginConfig
from factr_api.plugins import hookimpl

class HeavyConfig(PluginConfig):
    type: Literal["heavy_arm"] = "heavy_arm"

@hookimpl
def factr_register_followers(register):
    register("factr_fixture_heavy:FixtureArm", config_cls=HeavyConfig)
'''
    write_distribution(site_dir, "factr-light", "factr_fixture_light", light)
    reg = make_plugin_manager(only=["factr-light"]).registry
    entry = reg.get("follower", "heavy_arm")
    assert "factr_fixture_heavy" not in sys.modules
    assert entry.cls.__name__ == "FixtureArm"
    assert "factr_fixture_heavy" in sys.modules
