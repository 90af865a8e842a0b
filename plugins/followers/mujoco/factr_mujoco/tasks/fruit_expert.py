"""Scripted fruit_pick_place expert: top-down grasp with a gentle grip (the fingers are commanded to close only
a few millimetres past the fruit's width, so the P-controlled fingers squeeze with ~10 N, not their 35 N
maximum), lift, carry over the bowl, lower, open, retreat."""

from __future__ import annotations

import numpy as np

from factr_api.interfaces import ScriptedExpert
from factr_mujoco.ik import down_rotation
from factr_mujoco.tasks.motion import CartesianMover

SQUEEZE = 0.003  # m per finger past the surface: ~9 N at the fingers' 3000 N/m
UP = np.array([0.0, 0.0, 1.0])


class FruitExpert(ScriptedExpert):
    def __init__(self, task):
        self.task = task

    def reset(self, world) -> None:
        self.mover = CartesianMover(world, 0, down_rotation(np.pi / 4), speed=0.25)
        self.phase = "above"
        self.t_phase = None
        self.grip = 0.0

    def _gentle_grip(self) -> float:
        arm = self.mover.arm.model
        opening = max(0.0, self.task.half_width(self.task.variant) - SQUEEZE)
        return float(np.clip(1.0 - opening / arm.finger_open, 0.0, 1.0))

    def action(self, world, t: float):
        pos, _ = world.object_pose()
        cfg = self.task.config
        h = self.task.half_height(self.task.variant)
        # finger pads around the equator, but the hand between the fingers must stay clear of the fruit's top
        top = pos[2] + h
        grasp_z = max(0.008, pos[2] - 0.01, top + 0.004 - self.mover.arm.model.palm_bottom)
        bowl = np.array([cfg.bowl_x, cfg.bowl_y, 0.0])
        speed, wait = 0.25, None
        if self.phase == "above":
            goal, self.grip = np.array([pos[0], pos[1], 2 * h + 0.12]), 0.0
            nxt = "down"
        elif self.phase == "down":
            goal, nxt, speed = np.array([pos[0], pos[1], grasp_z]), "close", 0.15
        elif self.phase == "close":
            goal, self.grip, nxt, wait = self.mover.point, self._gentle_grip(), "lift", 0.6
        elif self.phase == "lift":
            goal, nxt, speed = self.mover.point * [1, 1, 0] + UP * 0.2, "carry", 0.15
        elif self.phase == "carry":
            goal, nxt = bowl + UP * 0.2, "lower"
        elif self.phase == "lower":
            goal, nxt, speed = bowl + UP * (0.012 + 2 * h - 0.015 + 0.01), "open", 0.1
        elif self.phase == "open":
            goal, self.grip, nxt, wait = self.mover.point, 0.0, "retreat", 0.5
        else:
            goal, nxt = bowl + UP * 0.25, None
        free = world.contact_force_between("object", world.arm(0)) < 0.5
        q = self.mover.step(goal, t, speed, correct=free and self.phase in ("above", "carry"))
        settle = self.phase in ("above", "down")  # the real hand, not just the command, must be in place
        placed = self.mover.at(goal, 0.003) and (not settle or self.mover.arrived(goal, 0.003, 0.003))
        if nxt is not None and placed:
            if wait is None or (self.t_phase is not None and t - self.t_phase >= wait):
                self.phase, self.t_phase = nxt, None
            elif self.t_phase is None:
                self.t_phase = t
        return q, np.array([self.grip])
