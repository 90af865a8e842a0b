"""`teleop:` — the haptic loop."""

from __future__ import annotations

from typing import Optional

from pydantic import Field

from factr_api.config.base import FactrModel


class SafetyConfig(FactrModel):
    max_joint_step: float = Field(0.05, gt=0, description="largest follower target change per tick, rad")
    max_joint_velocity: Optional[float] = Field(None, gt=0, description="rad/s cap on target motion; default: the arm's")
    stale_follower_s: float = Field(0.05, gt=0, description="follower state older than this fades force feedback out")
    stale_leader_s: float = Field(0.05, gt=0, description="leader stream older than this makes the follower hold")
    startup_threshold: float = Field(0.2, gt=0, description="rad; above this leader/follower gap, align slowly first")
    startup_speed: float = Field(0.3, gt=0, description="rad/s of the slow start-up alignment")


class TeleopConfig(FactrModel):
    rate_hz: float = Field(500.0, ge=50, le=2000, description="haptic loop rate")
    duration_s: Optional[float] = Field(None, gt=0, description="stop after this long; default: until stopped")
    safety: SafetyConfig = SafetyConfig()


def build(slots):
    return TeleopConfig
