"""`train:` — policy training with a curriculum."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

from pydantic import Field

from factr_api.config.base import FactrModel


def build(slots):
    class CurriculumConfig(FactrModel):
        operator: Optional[slots.of("curriculum_operator")] = Field(None, description="none: no curriculum")
        scheduler: Optional[slots.of("curriculum_scheduler")] = None

    class TrainConfig(FactrModel):
        policy: slots.of("policy")
        curriculum: CurriculumConfig = CurriculumConfig()
        dataset: Optional[Path] = Field(None, description="dataset folder; default: record.root")
        output: Optional[Path] = Field(None, description="checkpoint folder; default: <output_dir>/train")
        steps: int = Field(20000, ge=1)
        batch_size: int = Field(128, ge=1)
        lr: float = Field(3e-4, gt=0)
        weight_decay: float = Field(0.05, ge=0)
        betas: tuple[float, float] = (0.9, 0.95)
        warmup_steps: int = Field(500, ge=0)
        grad_clip: Optional[float] = Field(1.0, gt=0)
        loss: str = Field("l1", pattern="^(l1|mse)$")
        val_fraction: float = Field(0.1, ge=0, lt=1)
        num_workers: int = Field(0, ge=0)
        device: str = Field("cpu", description="cpu, cuda, cuda:N")
        log_every: int = Field(50, ge=1)
        checkpoint_every: int = Field(1000, ge=1)

    return TrainConfig
