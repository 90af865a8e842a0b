"""Running a scripted expert episode directly on a world (tests, benchmarks, dataset smoke runs).

The runtime does the same through leaders and followers; this helper drives the arms' controllers directly,
with the same clamping the `Follower.command` template applies.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class EpisodeResult:
    success: bool
    duration_s: float
    steps: int
    object_trace: list = field(default_factory=list)  # object position every 0.1 s


def command_arms(world, q_all: np.ndarray, grippers) -> None:
    for i in range(world.n_arms):
        arm = world.arm(i)
        q = np.asarray(q_all[i * arm.model.dof:(i + 1) * arm.model.dof], float)
        arm.controller.target = np.clip(q, arm.model.lower, arm.model.upper)
        if grippers is not None:
            arm.gripper.command = float(np.clip(grippers[i], 0.0, 1.0))


def run_expert_episode(world, task, seed: int, variant=None, tick_s: float = 0.01,
                       max_duration_s: float | None = None, stop_on_success: bool = True,
                       on_tick=None) -> EpisodeResult:
    """Reset (seeded) with `variant` (default: the task's first train object), then let the expert act every
    `tick_s` until success or the time limit."""
    variant = variant or task.default_variant()
    task.reset(world, np.random.default_rng(seed), variant)
    expert = task.expert()
    expert.reset(world)
    limit = max_duration_s or task.max_duration_s
    t0 = world.sim_time
    trace, steps = [], 0
    while world.sim_time - t0 < limit:
        t = world.sim_time - t0
        q, g = expert.action(world, t)
        command_arms(world, q, g)
        world.advance(tick_s)
        steps += 1
        task.update(world, world.sim_time - t0)
        if on_tick is not None:
            on_tick(world, t)
        if steps % max(1, int(round(0.1 / tick_s))) == 0:
            trace.append(world.object_pose()[0])
        if stop_on_success and task.success(world):
            break
    return EpisodeResult(task.success(world), world.sim_time - t0, steps, trace)
