"""The safety supervisor every leader-follower session runs through (see supervisor.py for the modes)."""

from factr_api.safety.estop import SoftEStop
from factr_api.safety.events import Trip, TripLog
from factr_api.safety.shutdown import make_safe
from factr_api.safety.supervisor import ArmSupervisor, is_feedback_term

__all__ = ["ArmSupervisor", "SoftEStop", "Trip", "TripLog", "is_feedback_term", "make_safe"]
