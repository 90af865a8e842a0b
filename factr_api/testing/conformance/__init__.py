"""Conformance suites. Subclass one, implement `make()`, and pytest runs the contract checks."""

from factr_api.testing.conformance.devices import FollowerConformance, LeaderConformance
from factr_api.testing.conformance.registration import RegistrationConformance
from factr_api.testing.conformance.torque_term import TorqueTermConformance

__all__ = ["FollowerConformance", "LeaderConformance", "RegistrationConformance", "TorqueTermConformance"]
