"""Joint offsets and signs of one physical leader arm, found against a known pose and stored as JSON.

Joint angle from servo angle: ``q = sign * (raw - offset)`` with `raw` the servo's present position in rad.
Calibration puts the arm in the known pose ``q*`` and solves ``offset = raw - sign * q*``:
- mode ``quarter_turn`` (default) snaps each offset to the nearest multiple of π/2: the servo horns are mounted
  in quarter-turn steps, so a pose set by eye within ±45° still gives the exact offset;
- mode ``exact`` keeps the measured offset (the pose must be held precisely, e.g. in a jig).

At every launch the stored offsets are reused (no recalibration). A servo reports its angle within one turn at
power-up, so a joint may come up a whole turn away from where it was calibrated; `resolve_turns` picks, per
joint, the turn that puts it within ±180° of the calibration pose, so any start pose within half a turn of it
works, far more than ±45°.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from factr_api.errors import FactrError

FORMAT_VERSION = 1
QUARTER_TURN = math.pi / 2


def default_calibration_dir() -> Path:
    env = os.environ.get("FACTR_CALIBRATION_DIR")
    if env:
        return Path(env)
    base = Path(os.environ.get("XDG_CONFIG_HOME", Path.home() / ".config"))
    return base / "factr" / "calibration" / "dynamixel"


def calibration_path(leader_id: str, directory: Optional[str] = None) -> Path:
    return (Path(directory) if directory else default_calibration_dir()) / f"{leader_id}.json"


@dataclass
class Calibration:
    leader_id: str
    servo_ids: list[int]
    servo_models: list[str]
    offsets: list[float]  # rad, per arm joint
    signs: list[int]  # ±1, per arm joint
    pose: list[float]  # the known pose it was made against, rad
    mode: str = "quarter_turn"
    gripper_open: Optional[float] = None  # trigger servo angle (rad) when released
    created: str = field(default_factory=lambda: time.strftime("%Y-%m-%dT%H:%M:%S%z"))
    version: int = FORMAT_VERSION

    # -- persistence ----------------------------------------------------------------------------------------
    def save(self, path: Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(asdict(self), indent=2) + "\n")
        tmp.replace(path)  # atomic: a crash never leaves half a calibration
        return path

    @classmethod
    def load(cls, path: Path) -> "Calibration":
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except FileNotFoundError:
            raise FactrError(f"calibration file {path} does not exist") from None
        except (OSError, ValueError) as exc:
            raise FactrError(f"calibration file {path} is not readable JSON ({exc}); recalibrate with "
                             "`factr calibrate`") from None
        if not isinstance(data, dict) or data.get("version") != FORMAT_VERSION:
            raise FactrError(f"calibration file {path} has an unknown format (version "
                             f"{data.get('version') if isinstance(data, dict) else '?'}, expected {FORMAT_VERSION}); "
                             "recalibrate with `factr calibrate`")
        try:
            return cls(**data)
        except TypeError as exc:
            raise FactrError(f"calibration file {path} is malformed: {exc}") from None

    # -- use ------------------------------------------------------------------------------------------------
    def check_matches(self, leader_id: str, servo_ids: Sequence[int], servo_models: Sequence[str],
                      path: Path, n_joints: Optional[int] = None) -> None:
        """Refuse a calibration made for another arm (a different id, servo set or models)."""
        problems = []
        if self.leader_id != leader_id:
            problems.append(f"it is for leader '{self.leader_id}', this is '{leader_id}'")
        if list(self.servo_ids) != list(servo_ids):
            problems.append(f"it has servo IDs {self.servo_ids}, this arm {list(servo_ids)}")
        elif list(self.servo_models) != list(servo_models):
            problems.append(f"it has servo models {self.servo_models}, this arm {list(servo_models)}")
        if n_joints is None:
            n_joints = len(servo_ids) - (1 if self.gripper_open is not None else 0)
        if not problems and not (len(self.offsets) == len(self.signs) == len(self.pose) == n_joints):
            problems.append(f"it has {len(self.offsets)} joint offsets, this arm {n_joints} joints")
        if problems:
            raise FactrError(f"calibration file {path} belongs to another arm: " + "; ".join(problems)
                             + ". Recalibrate this arm with `factr calibrate`, or fix leader_id")

    def joint_angles(self, raw: np.ndarray) -> np.ndarray:
        """q = sign * (raw - offset) for the arm joints (no turn correction)."""
        return np.asarray(self.signs, float) * (np.asarray(raw, float) - np.asarray(self.offsets, float))

    def resolve_turns(self, raw: np.ndarray) -> np.ndarray:
        """Whole-turn correction per joint (rad, multiples of 2π) that brings q within ±π of the pose."""
        q = self.joint_angles(raw)
        pose = np.asarray(self.pose, float)
        return -2.0 * math.pi * np.round((q - pose) / (2.0 * math.pi))


def solve_offsets(raw: Sequence[float], pose: Sequence[float], signs: Sequence[int],
                  mode: str = "quarter_turn") -> list[float]:
    raw, pose, signs = np.asarray(raw, float), np.asarray(pose, float), np.asarray(signs, float)
    offsets = raw - signs * pose
    if mode == "quarter_turn":
        offsets = np.round(offsets / QUARTER_TURN) * QUARTER_TURN
    elif mode != "exact":
        raise FactrError(f"calibration mode '{mode}' is not one of: quarter_turn, exact")
    return [float(o) for o in offsets]


def detect_signs(raw_at_pose: Sequence[float], raw_moved: Sequence[float], min_motion_rad: float = 0.15) -> list[int]:
    """Signs from a second reading taken after the operator moved every joint in its positive direction."""
    delta = np.asarray(raw_moved, float) - np.asarray(raw_at_pose, float)
    still = [i + 1 for i, d in enumerate(delta) if abs(d) < min_motion_rad]
    if still:
        raise FactrError(f"joint(s) {still} moved less than {math.degrees(min_motion_rad):.0f}°; move every joint "
                         "clearly in its positive direction and try again")
    return [1 if d > 0 else -1 for d in delta]


def calibrate_from_readings(leader_id: str, servo_ids: Sequence[int], servo_models: Sequence[str],
                            raw_arm: Sequence[float], pose: Sequence[float], signs: Sequence[int],
                            mode: str = "quarter_turn", raw_gripper: Optional[float] = None) -> Calibration:
    if len(pose) != len(raw_arm) or len(signs) != len(raw_arm):
        raise FactrError(f"calibration pose has {len(pose)} values and signs {len(signs)}, but the arm has "
                         f"{len(raw_arm)} joints")
    offsets = solve_offsets(raw_arm, pose, signs, mode)
    return Calibration(leader_id=leader_id, servo_ids=list(servo_ids), servo_models=list(servo_models),
                       offsets=offsets, signs=[int(s) for s in signs], pose=[float(p) for p in pose], mode=mode,
                       gripper_open=None if raw_gripper is None else float(raw_gripper))
