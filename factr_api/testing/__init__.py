"""Shipped test kit for plugin authors: conformance suites (one per interface) and device emulators.

A plugin proves its implementation keeps the contract with about ten lines::

    from factr_api.testing.conformance import FollowerConformance

    class TestMyArm(FollowerConformance):
        def make(self):
            return MyArm(MyArm.Config())

The pytest plugin (registered through ``pytest11``) adds the `factr_plugin_manager` fixture.
"""
