"""Adaptive curriculum: sigma decays from a signal the trainer measures (the paper's stated future work).

The trainer calls ``observe(step, metrics)`` whenever it has a measurement (``step`` = gradient steps taken);
metrics without the configured key, or with a non-finite value, are ignored. The scheduler keeps a *level*
(starting at sigma0) and returns

    sigma(step) = max(sigma_final, min(level, cap(step)))

where cap is the linear schedule sigma0 -> sigma_final over (warmup_steps, total_steps] when ``guarantee_end``
(default) and sigma0 otherwise. So the signal can only make the curriculum *faster* than linear; when it never
fires, the run still ends with clean inputs, which the paper found necessary (fixed blur did worse).
Nothing decays during the warm-up.

signal ``force_attention`` (metric ``force_attention``: the force share of the decoder cross-attention, in [0, 1])
    a = EMA of the observations with factor ``smoothing`` (a <- smoothing * a + (1 - smoothing) * x).
    At an observation at step s, if a >= ``target_attention``, the level falls by
    (sigma0 - sigma_final) / fast_decay_steps for every post-warm-up step since the previous observation
    (so the rule does not depend on how often the trainer observes); otherwise it holds.
    Why decay on *high* force attention: the blur exists to make the policy learn to use force; once it attends
    to force enough, vision can be released. If force attention drops below the target (the policy starts to
    lean on the sharper images), the release pauses and the curriculum keeps pressure on force.

signal ``val_loss`` (metric ``val_loss``, plateau detection)
    An observation improves when val_loss < best - min_delta (best is tracked from the first observation, warm-up
    included). After the warm-up, each observation that does not improve counts; ``patience`` of them in a row
    remove one decay step, ``decay_step * (sigma0 - sigma_final)``, from the level and reset the count.
    Rationale: the policy has learned what it can at this blur level, so reveal more of the image.

All state is plain Python numbers; `state_dict` is JSON-serialisable and round-trips exactly.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Optional

from factr_api.interfaces import BuildContext, CurriculumScheduler
from factr_curriculum.config import AdaptiveSchedulerConfig
from factr_curriculum.schedulers import check_step, resolve_total_steps

_STATE_KEYS = ("signal", "total_steps", "level", "ema", "best", "bad", "last_step", "decays")


class AdaptiveScheduler(CurriculumScheduler):
    type_name = "adaptive"
    Config = AdaptiveSchedulerConfig

    def __init__(self, config: AdaptiveSchedulerConfig, total_steps: Optional[int] = None):
        self.config = config
        self.signal = config.signal
        self.sigma0 = float(config.sigma0)
        self.sigma_final = float(config.sigma_final)
        self.warmup_steps = int(config.warmup_steps)
        self.total_steps = resolve_total_steps(config, total_steps)
        self.level = self.sigma0
        self.ema: Optional[float] = None
        self.best: Optional[float] = None
        self.bad = 0
        self.last_step: Optional[int] = None
        self.decays = 0  # observations that lowered the level (for logs)

    @classmethod
    def from_config(cls, config, ctx: BuildContext | None = None):
        return cls(config, total_steps=(ctx.extras.get("total_steps") if ctx is not None else None))

    # -- the schedule ------------------------------------------------------------------------------------
    @property
    def fast_decay_steps(self) -> int:
        if self.config.fast_decay_steps is not None:
            return int(self.config.fast_decay_steps)
        return max(1, (self.total_steps - self.warmup_steps) // 2)

    def cap(self, step: int) -> float:
        """The most sigma can be at `step`: the linear schedule (guarantee_end) or sigma0."""
        if not self.config.guarantee_end or step <= self.warmup_steps:
            return self.sigma0
        if step >= self.total_steps:
            return self.sigma_final
        p = (step - self.warmup_steps) / (self.total_steps - self.warmup_steps)
        return self.sigma_final + (self.sigma0 - self.sigma_final) * (1.0 - p)

    def sigma(self, step: int) -> float:
        step = check_step(step)
        return max(self.sigma_final, min(self.level, self.cap(step)))

    def _lower(self, step: int, amount: float) -> None:
        # Lower from what sigma is now (the cap may already be below the level), so every decay is visible.
        before = min(self.level, self.cap(step))
        self.level = max(self.sigma_final, before - amount)
        if self.level < before:
            self.decays += 1

    # -- learning from the signal ------------------------------------------------------------------------
    def observe(self, step: int, metrics: Mapping[str, float]) -> None:
        step = check_step(step)
        if self.signal not in metrics:
            return
        value = float(metrics[self.signal])
        if not math.isfinite(value):
            return
        if self.signal == "force_attention":
            self._observe_attention(step, value)
        else:
            self._observe_loss(step, value)

    def _observe_attention(self, step: int, share: float) -> None:
        if not 0.0 <= share <= 1.0:
            raise ValueError(f"force_attention is a share of attention and must be in [0, 1], got {share}")
        beta = self.config.smoothing
        self.ema = share if self.ema is None else beta * self.ema + (1.0 - beta) * share
        since = self.warmup_steps if self.last_step is None else max(self.warmup_steps, self.last_step)
        elapsed = max(0, step - since)
        if elapsed > 0 and self.ema >= self.config.target_attention:
            self._lower(step, (self.sigma0 - self.sigma_final) * elapsed / self.fast_decay_steps)
        self.last_step = step if self.last_step is None else max(self.last_step, step)

    def _observe_loss(self, step: int, loss: float) -> None:
        self.last_step = step if self.last_step is None else max(self.last_step, step)
        if self.best is None or loss < self.best - self.config.min_delta:
            self.best = loss
            self.bad = 0
            return
        if step <= self.warmup_steps:
            return
        self.bad += 1
        if self.bad >= self.config.patience:
            self._lower(step, self.config.decay_step * (self.sigma0 - self.sigma_final))
            self.bad = 0

    # -- checkpointing -----------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "signal": self.signal,
            "total_steps": self.total_steps,
            "level": self.level,
            "ema": self.ema,
            "best": self.best,
            "bad": self.bad,
            "last_step": self.last_step,
            "decays": self.decays,
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        missing = [k for k in _STATE_KEYS if k not in state]
        if missing:
            raise ValueError(f"adaptive scheduler state lacks {', '.join(missing)}")
        if state["signal"] != self.signal:
            raise ValueError(
                f"checkpoint's adaptive scheduler followed signal '{state['signal']}', this config uses "
                f"'{self.signal}'; resume with the same curriculum config"
            )
        self.total_steps = int(state["total_steps"])
        self.level = float(state["level"])
        self.ema = None if state["ema"] is None else float(state["ema"])
        self.best = None if state["best"] is None else float(state["best"])
        self.bad = int(state["bad"])
        self.last_step = None if state["last_step"] is None else int(state["last_step"])
        self.decays = int(state["decays"])
