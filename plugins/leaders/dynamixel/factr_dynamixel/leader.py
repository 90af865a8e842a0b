"""The FACTR leader arm on Dynamixel servos: current control, one sync read and one sync write per tick.

connect() checks everything that can be wrong before any torque is enabled: the port, the USB latency timer,
every servo's ID and model, the calibration file, Hardware Error Status; then it configures current mode and the
bus watchdog, and only then enables torque. Every exit path (close, exception, lost bus, SIGTERM, Ctrl-C,
interpreter exit) switches the torque off; a stalled host is covered by the servos' own watchdog.
The bus is injectable (`bus=`, see `factr_dynamixel.transport.ServoTransport`), so the transport stays separable.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Optional

import numpy as np

from factr_api.errors import DeviceError, FactrError
from factr_api.interfaces import Leader
from factr_api.types import LeaderState
from factr_dynamixel import control_table as ct
from factr_dynamixel import safety
from factr_dynamixel.calibration import Calibration, calibration_path
from factr_dynamixel.config import DynamixelLeaderConfig
from factr_dynamixel.latency import latency_advice

log = logging.getLogger(__name__)


class DynamixelLeader(Leader):
    type_name = "dynamixel"
    Config = DynamixelLeaderConfig
    has_gripper = True

    def __init__(self, config: DynamixelLeaderConfig, bus=None):
        self.config = config
        self.has_gripper = config.gripper
        self._models = [ct.servo_model(m) for m in config.servo_models]
        self._ids = list(config.servo_ids)
        self._dof = config.declared_dof()
        self._arm_models = self._models[: self._dof]
        self._limits = np.array([m.torque_limit_nm for m in self._arm_models]) * config.torque_limit_fraction
        self._kt = np.array([m.torque_constant for m in self._models])
        self._unit = np.array([m.current_unit_a for m in self._models])
        self._current_limit = np.array([m.current_limit_raw for m in self._models])
        if bus is None:
            from factr_dynamixel.bus import DynamixelBus

            bus = DynamixelBus(config.port, config.baudrate, retries=config.retries,
                               packet_timeout_ms=config.packet_timeout_ms)
        self.bus = bus
        self.calibration: Optional[Calibration] = None
        self._turns = np.zeros(self._dof)
        self._signs = np.ones(self._dof)
        self._offsets = np.zeros(self._dof)
        self._torque_on = False
        self._fault: Optional[str] = None  # why torque was cut by a fault; writes refuse until reconnect
        self._connected = False
        self._dynamics = None
        self._dynamics_loaded = False
        self.last_sent_current = np.zeros(len(self._ids), dtype=np.int64)  # raw units, per servo

    # -- Leader contract ------------------------------------------------------------------------------------
    @property
    def dof(self) -> int:
        return self._dof

    @property
    def torque_limits(self) -> np.ndarray:
        return self._limits.copy()

    @property
    def gripper_torque_limit(self) -> float:
        return self._models[-1].torque_limit_nm * self.config.torque_limit_fraction if self.has_gripper else 0.0

    @property
    def servo_ids(self) -> list[int]:
        return list(self._ids)

    @property
    def torque_enabled(self) -> bool:
        return self._torque_on

    @property
    def calibration_file(self) -> Path:
        return calibration_path(self.config.leader_id, self.config.calibration_dir)

    @property
    def dynamics(self):
        """The leader's pinocchio model from factr-leader (imported on first use), or None when that package is
        not installed — then terms that need gravity/Jacobian report it clearly."""
        if not self._dynamics_loaded:
            self._dynamics_loaded = True
            try:
                from factr_leader.model.dynamics import PinocchioDynamics
            except ImportError as exc:
                if self.config.urdf is not None:
                    raise FactrError(f"urdf: '{self.config.urdf}' needs the factr-leader package for its dynamics "
                                     "model: pip install factr-leader") from None
                log.warning("leader dynamics unavailable (%s); pip install factr-leader for gravity/null-space terms",
                            exc)
                return None
            self._dynamics = PinocchioDynamics(self.config.urdf, dof=self._dof, config_path="urdf")
        return self._dynamics

    def connect(self) -> None:
        if self._connected:
            return
        try:
            self._prepare()
        except BaseException:
            self._fail_safe("connect failed")
            self.bus.close()
            raise
        self._connected = True
        self._fault = None

    def _prepare(self) -> None:
        """Every check first, torque last."""
        cfg = self.config
        self.bus.open()
        advice = latency_advice(cfg.port)
        if advice:
            if cfg.require_low_latency:
                raise DeviceError(advice)
            log.warning(advice)
        self.bus.verify(dict(zip(self._ids, cfg.servo_models)))
        self._load_calibration()
        errors = self.bus.hardware_errors(self._ids)
        if errors:
            raise DeviceError("servo hardware error before start: " + "; ".join(
                f"ID {i}: {ct.describe_hardware_error(b)}" for i, b in errors.items())
                + ". Remove the cause, then power-cycle (or reboot) the servos")
        self.bus.set_torque(self._ids, False)  # EEPROM (operating mode) is writable only with torque off
        for dxl_id in self._ids:
            if self.bus.read(dxl_id, ct.OPERATING_MODE, 1) != ct.MODE_CURRENT:
                self.bus.write(dxl_id, ct.OPERATING_MODE, 1, ct.MODE_CURRENT)
        self.bus.set_watchdog(self._ids, cfg.watchdog_ms)
        self._send_currents(np.zeros(len(self._ids), dtype=np.int64))
        raw = self._read_raw()
        self._turns = self.calibration.resolve_turns(raw.position[: self._dof] * ct.RAD_PER_PULSE)
        _ = self.dynamics  # a bad URDF must fail here, before torque
        self.bus.set_torque(self._ids, True)
        self._torque_on = True
        safety.watch(self)

    def _load_calibration(self) -> None:
        path = self.calibration_file
        if not path.exists():
            raise FactrError(f"leader '{self.config.leader_id}' is not calibrated ({path} does not exist). Put the "
                             f"arm in the calibration pose and run `factr calibrate <config>`")
        cal = Calibration.load(path)
        cal.check_matches(self.config.leader_id, self._ids, self.config.servo_models, path, self._dof)
        if self.has_gripper and cal.gripper_open is None:
            raise FactrError(f"calibration file {path} has no gripper trigger position but the config has "
                             "gripper: true; recalibrate with `factr calibrate`")
        if self.config.joint_signs is not None and list(self.config.joint_signs) != list(cal.signs):
            raise FactrError(f"joint_signs {list(self.config.joint_signs)} differ from the signs {cal.signs} stored in "
                             f"{path}; recalibrate with `factr calibrate` (or drop joint_signs to use the stored ones)")
        self.calibration = cal
        self._signs = np.asarray(cal.signs, float)
        self._offsets = np.asarray(cal.offsets, float)

    def _read_raw(self):
        try:
            block = self.bus.read_state(self._ids)
        except DeviceError as exc:
            self._fail_safe(str(exc))
            raise
        if self.bus.alerts & set(self._ids):
            self._fail_safe("servo hardware error")
            bad = sorted(self.bus.alerts & set(self._ids))
            details = []
            for dxl_id in bad:
                try:
                    bits = self.bus.read(dxl_id, ct.HARDWARE_ERROR_STATUS, 1)
                    details.append(f"ID {dxl_id}: {ct.describe_hardware_error(bits)}")
                except DeviceError:
                    details.append(f"ID {dxl_id}: (error status unreadable)")
            raise DeviceError("servo hardware error, torque switched off: " + "; ".join(details))
        return block

    def read(self) -> LeaderState:
        if not self._connected:
            raise DeviceError("leader is not connected; call connect() first")
        raw = self._read_raw()
        t = time.monotonic()
        pos = raw.position * ct.RAD_PER_PULSE
        q = self._signs * (pos[: self._dof] - self._offsets) + self._turns
        dq = self._signs * raw.velocity[: self._dof] * ct.RAD_S_PER_VELOCITY_UNIT
        current = raw.current[: self._dof] * self._unit[: self._dof]  # A, arm joints (servo side sign)
        gripper = None
        if self.has_gripper:
            travel = self.config.gripper_sign * (pos[-1] - self.calibration.gripper_open)
            gripper = float(np.clip(travel / self.config.gripper_travel_rad, 0.0, 1.0))
        return LeaderState(t=t, q=q, dq=dq, gripper=gripper, current=current)

    def torque_to_current(self, tau: np.ndarray, gripper_torque: Optional[float] = None) -> np.ndarray:
        """Goal Current (raw units, per servo) for joint torques (N·m) and the trigger torque."""
        servo_tau = np.zeros(len(self._ids))
        servo_tau[: self._dof] = self._signs * tau
        if self.has_gripper:
            servo_tau[-1] = self.config.gripper_sign * (gripper_torque or 0.0)
        raw = np.round(servo_tau / self._kt / self._unit).astype(np.int64)
        return np.clip(raw, -self._current_limit, self._current_limit)

    def _write_torque_impl(self, tau: np.ndarray, gripper_torque: Optional[float]) -> None:
        if not self._connected:
            raise DeviceError("leader is not connected; call connect() first")
        if self._fault is not None:
            raise DeviceError(f"leader torque was switched off after a fault ({self._fault}); close the leader "
                              "and connect again once the cause is fixed")
        try:
            self._send_currents(self.torque_to_current(tau, gripper_torque))
            if not self._torque_on:  # after an intentional disable_torque(): resume, current already set
                self.bus.set_torque(self._ids, True)
                self._torque_on = True
        except DeviceError as exc:
            self._fail_safe(str(exc))
            raise

    def _send_currents(self, raw: np.ndarray) -> None:
        self.bus.sync_write(self._ids, ct.GOAL_CURRENT, 2, raw.tolist())
        self.last_sent_current = raw

    def disable_torque(self) -> None:
        """Zero current, then torque off on every servo; never raises (it runs on every exit path)."""
        if not self.bus.is_open:
            self._torque_on = False
            return
        try:
            self._send_currents(np.zeros(len(self._ids), dtype=np.int64))
        except Exception:
            pass
        self._cut_torque()
        for dxl_id in self._ids:  # confirm servo by servo while the bus still answers
            try:
                self.bus.write(dxl_id, ct.TORQUE_ENABLE, 1, 0)
            except Exception:
                break  # a dead bus: the broadcast above and the servos' watchdog are all we have

    def _cut_torque(self) -> None:
        """Torque off with a broadcast write: needs no answer, so it reaches servos even when replies are lost."""
        self.bus.torque_off_everywhere()
        self._torque_on = False

    def _fail_safe(self, reason: str) -> None:
        self._cut_torque()
        self._fault = reason

    def calibrate(self) -> None:
        """Calibrate against `calibration_pose` with the arm held there now (see `factr calibrate`). Runs before
        connect(): the arm must be torque-free while the operator holds it."""
        from factr_dynamixel.calibrate import calibrate_leader

        if self._connected:
            raise DeviceError("calibrate() must run before connect(); close the leader first")
        try:
            calibrate_leader(self.config, bus=self.bus)
        finally:
            self.bus.close()

    def _close_impl(self) -> None:
        try:
            self.disable_torque()
        finally:
            safety.forget(self)
            self._connected = False
            self.bus.close()
