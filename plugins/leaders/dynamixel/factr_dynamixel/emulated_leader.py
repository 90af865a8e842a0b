"""`dynamixel_emulated`: the Dynamixel leader running its real code path — dynamixel-sdk, the bus, calibration
file, checks, watchdog, torque-off — against the device emulator, so a "hardware" leader can be teleoperated in
simulation. The emulator is stepped in lockstep with the session (it is this leader's simulated world); the
simulated operator's hand (a joint-space spring-damper towards the expert's targets) and, with factr-leader
installed, the leader model's gravity push on the emulated shafts."""

from __future__ import annotations

import tempfile
from typing import Optional

import numpy as np

from factr_api.interfaces import OperatorDriven, Simulated
from factr_dynamixel.calibration import Calibration, calibration_path
from factr_dynamixel.config import EMULATED_START_POSE, EmulatedDynamixelLeaderConfig
from factr_dynamixel.emulator import DynamixelEmulator, ServoSpec
from factr_dynamixel.leader import DynamixelLeader

TRIGGER_OPEN_RAD = 2.0


class EmulatedDynamixelLeader(DynamixelLeader, Simulated, OperatorDriven):
    type_name = "dynamixel_emulated"
    Config = EmulatedDynamixelLeaderConfig

    def __init__(self, config: EmulatedDynamixelLeaderConfig):
        dof = config.declared_dof()
        signs = np.asarray(config.signs, float)
        # servo horns mounted half a turn from the joint zero, as on a real arm the calibration must recover
        offsets = np.full(dof, np.pi)
        if config.start_pose is not None:
            start = np.asarray(config.start_pose, float)
        else:
            start = np.asarray(EMULATED_START_POSE if dof == len(EMULATED_START_POSE) else config.calibration_pose)
        angles = list(offsets + signs * start) + ([TRIGGER_OPEN_RAD] if config.gripper else [])
        self.emulator = DynamixelEmulator(
            [ServoSpec(i, m, a) for i, m, a in zip(config.servo_ids, config.servo_models, angles)], realtime=False)
        self.emulator.start()
        self._tmp = tempfile.TemporaryDirectory(prefix="factr-dxl-emu-")
        config = config.model_copy(update={"port": self.emulator.port, "calibration_dir": self._tmp.name})
        Calibration(config.leader_id, list(config.servo_ids), list(config.servo_models), offsets.tolist(),
                    [int(s) for s in signs], list(config.calibration_pose), mode="quarter_turn",
                    gripper_open=TRIGGER_OPEN_RAD if config.gripper else None).save(
            calibration_path(config.leader_id, config.calibration_dir))
        super().__init__(config)
        self._servo_signs = signs
        self._servo_offsets = offsets
        self._target: Optional[np.ndarray] = None
        self._grip_target: Optional[float] = None
        self.emulator.external_torque = self._push

    # -- the outside world acting on the shafts ----------------------------------------------------------
    def _push(self, t: float, servos: dict) -> dict:
        ids = self.servo_ids
        raw = np.array([servos[i].q for i in ids[: self.dof]])
        dq_raw = np.array([servos[i].dq for i in ids[: self.dof]])
        q = self._servo_signs * (raw - self._servo_offsets)
        dq = self._servo_signs * dq_raw
        tau = np.zeros(self.dof)
        cfg = self.config
        if self._target is not None:
            tau += cfg.hand_stiffness * (self._target - q) - cfg.hand_damping * dq
        if cfg.gravity and self.dynamics is not None:
            tau -= np.asarray(self.dynamics.gravity(q))
        out = {i: float(s * t_) for i, s, t_ in zip(ids, self._servo_signs, tau)}
        if cfg.gripper and self._grip_target is not None:
            trig = servos[ids[-1]]
            want = TRIGGER_OPEN_RAD + cfg.gripper_sign * self._grip_target * cfg.gripper_travel_rad
            out[ids[-1]] = 0.5 * (want - trig.q) - 0.02 * trig.dq
        return out

    # -- OperatorDriven / Simulated -----------------------------------------------------------------------
    def set_operator_target(self, q: np.ndarray, gripper: Optional[float] = None) -> None:
        self._target = np.asarray(q, float).copy()
        self._grip_target = gripper

    @property
    def sim_time(self) -> float:
        return self.emulator.now

    def advance(self, dt: float) -> None:
        if self.bus.is_open:
            try:  # a round trip guarantees the emulator applied this tick's sync write before time moves
                self.bus.ping(self.servo_ids[0])
            except Exception:
                pass  # a fault injected by a test; the next read reports it
        self.emulator.advance(dt)

    def _close_impl(self) -> None:
        try:
            super()._close_impl()
        finally:
            self.emulator.stop()
            self._tmp.cleanup()
