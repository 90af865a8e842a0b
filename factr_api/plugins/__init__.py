"""Plugin machinery: pluggy hooks, the registry, and the manager factory."""

from factr_api.plugins.hookspecs import HOOK_NAMES, hookimpl, hookspec
from factr_api.plugins.manager import ENTRY_POINT_GROUP, FactrPluginManager, make_plugin_manager
from factr_api.plugins.registry import LoadFailure, Registration, RegistrationError, Registry

__all__ = [
    "ENTRY_POINT_GROUP",
    "HOOK_NAMES",
    "FactrPluginManager",
    "LoadFailure",
    "Registration",
    "RegistrationError",
    "Registry",
    "hookimpl",
    "hookspec",
    "make_plugin_manager",
]
