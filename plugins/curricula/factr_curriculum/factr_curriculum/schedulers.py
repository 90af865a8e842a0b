"""The paper's sigma schedulers (Sec. "Curriculum Schedulers"), with warm-up and a final sigma.

`step` is the number of gradient steps already taken (0 for the first one). With warm-up w, total steps N, initial
sigma0 and final sigma_f:

    sigma(step) = sigma0                                      for step <= w
                = sigma_f + (sigma0 - sigma_f) * f(p)         for w < step < N,   p = (step - w) / (N - w)
                = sigma_f                                     for step >= N

with f the paper's decay shape (`factr_curriculum.scale`). With w = 0 and sigma_f = 0 this is the paper's table
with n = step. N is the config's `total_steps`, else the train job's steps, which the trainer passes in
(``from_config(config, BuildContext(extras={"total_steps": steps}))`` or ``Scheduler(config, total_steps=steps)``).

Pure functions of the step; pure schedulers are plain Python (no torch).
"""

from __future__ import annotations

import numbers
from typing import Any, Mapping, Optional

from factr_api.errors import ConfigError
from factr_api.interfaces import BuildContext, CurriculumScheduler
from factr_curriculum import scale
from factr_curriculum.config import (
    ConstantSchedulerConfig,
    CosineSchedulerConfig,
    ExponentialSchedulerConfig,
    LinearSchedulerConfig,
    StepSchedulerConfig,
)

CONFIG_PATH = "train.curriculum.scheduler"


def check_step(step) -> int:
    if isinstance(step, bool) or not isinstance(step, numbers.Integral) or step < 0:
        raise ValueError(f"step must be a non-negative integer (gradient steps taken), got {step!r}")
    return int(step)


def resolve_total_steps(config, total_steps: Optional[int]) -> int:
    """The config's total_steps, else the one the trainer gives; checked against the warm-up."""
    total = config.total_steps if config.total_steps is not None else total_steps
    if total is None:
        raise ConfigError(
            f"{CONFIG_PATH}.total_steps",
            f"the {config.type} scheduler needs the number of steps to decay over: set total_steps, or build it "
            "with the train job's steps (Scheduler(config, total_steps=train.steps))",
        )
    total = int(total)
    if total <= config.warmup_steps:
        raise ConfigError(
            f"{CONFIG_PATH}.warmup_steps",
            f"warmup_steps ({config.warmup_steps}) must be smaller than the steps the curriculum runs ({total}); "
            "lower warmup_steps or raise total_steps",
        )
    return total


class ConstantScheduler(CurriculumScheduler):
    """sigma = sigma0 at every step (the fixed-scale ablation of the paper)."""

    type_name = "constant"
    Config = ConstantSchedulerConfig

    def __init__(self, config: ConstantSchedulerConfig, total_steps: Optional[int] = None):
        self.config = config
        self.sigma0 = float(config.sigma0)

    @classmethod
    def from_config(cls, config, ctx: BuildContext | None = None):
        return cls(config)

    def sigma(self, step: int) -> float:
        check_step(step)
        return self.sigma0


class DecayScheduler(CurriculumScheduler):
    """Warm-up, then sigma0 -> sigma_final along `shape(step)` over the decay span, then sigma_final."""

    def __init__(self, config, total_steps: Optional[int] = None):
        self.config = config
        self.sigma0 = float(config.sigma0)
        self.sigma_final = float(config.sigma_final)
        self.warmup_steps = int(config.warmup_steps)
        self.total_steps = resolve_total_steps(config, total_steps)

    @classmethod
    def from_config(cls, config, ctx: BuildContext | None = None):
        return cls(config, total_steps=(ctx.extras.get("total_steps") if ctx is not None else None))

    def _shape(self, done: int, span: int) -> float:  # pragma: no cover - subclasses define it
        raise NotImplementedError

    def sigma(self, step: int) -> float:
        step = check_step(step)
        if step <= self.warmup_steps:
            return self.sigma0
        if step >= self.total_steps:
            return self.sigma_final
        f = self._shape(step - self.warmup_steps, self.total_steps - self.warmup_steps)
        value = self.sigma_final + (self.sigma0 - self.sigma_final) * f
        # float rounding must never take sigma outside [sigma_final, sigma0]
        return min(self.sigma0, max(self.sigma_final, value))

    def state_dict(self) -> dict:
        # The schedule is pure; keeping N makes a resumed run decay over the same span.
        return {"total_steps": self.total_steps}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        total = int(state["total_steps"])
        if total <= self.warmup_steps:
            raise ValueError(f"saved total_steps {total} is not above warmup_steps {self.warmup_steps}")
        self.total_steps = total


class LinearScheduler(DecayScheduler):
    type_name = "linear"
    Config = LinearSchedulerConfig

    def _shape(self, done, span):
        return scale.linear_shape(done / span)


class CosineScheduler(DecayScheduler):
    type_name = "cosine"
    Config = CosineSchedulerConfig

    def _shape(self, done, span):
        return scale.cosine_shape(done / span)


class ExponentialScheduler(DecayScheduler):
    type_name = "exponential"
    Config = ExponentialSchedulerConfig

    def _shape(self, done, span):
        return scale.exponential_shape(done / span, self.config.rate)


class StepScheduler(DecayScheduler):
    type_name = "step"
    Config = StepSchedulerConfig

    def _shape(self, done, span):
        return scale.step_shape(done, span, self.config.d_steps)
