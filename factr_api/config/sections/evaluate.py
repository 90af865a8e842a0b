"""`eval:` — policy rollouts in a sim task."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

from pydantic import Field

from factr_api.config.base import FactrModel


class EvalConfig(FactrModel):
    checkpoint: Optional[Path] = Field(None, description="checkpoint file; default: the train job's final one")
    object_sets: list[str] = Field(["train", "test"], min_length=1)
    episodes: int = Field(10, ge=1, description="seeded episodes per object")
    recovery: bool = Field(False, description="knock the object down after the first success; score the second")
    plot_episodes: list[int] = Field([0], description="episodes whose attention/torque plots are written")


def build(slots):
    return EvalConfig
