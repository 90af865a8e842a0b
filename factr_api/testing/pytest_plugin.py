"""pytest plugin: fixtures for factr plugin tests."""

from __future__ import annotations

import pytest


@pytest.fixture
def factr_plugin_manager():
    """A fresh plugin manager with every installed plugin loaded. Build your own with
    `factr_api.plugins.make_plugin_manager(plugins=[module], autoload=False)` to test one plugin in isolation."""
    from factr_api.plugins import make_plugin_manager

    return make_plugin_manager()


@pytest.fixture
def factr_registry(factr_plugin_manager):
    return factr_plugin_manager.registry
