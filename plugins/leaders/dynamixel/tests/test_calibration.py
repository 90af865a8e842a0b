"""Calibration: offsets and signs against a known pose, persisted per leader id, reused at launch."""

import json
import math

import numpy as np
import pytest

from factr_api.errors import FactrError
from factr_dynamixel import control_table as ct
from factr_dynamixel.calibrate import calibrate_leader
from factr_dynamixel.calibration import Calibration, detect_signs, solve_offsets
from factr_dynamixel.config import FACTR_CALIBRATION_POSE
from factr_dynamixel.leader import DynamixelLeader
from factr_dynamixel.testing import (HORN_OFFSETS, PLACEMENT_ERROR, SIGNS, emulator_config,
                                     place_near_calibration_pose, servo_angles_at, set_arm_pose)

POSE = np.asarray(FACTR_CALIBRATION_POSE)


def test_quarter_turn_offsets_absorb_placement_errors_below_45_degrees():
    raw = servo_angles_at(POSE + np.array(PLACEMENT_ERROR))
    np.testing.assert_allclose(solve_offsets(raw, POSE, SIGNS), HORN_OFFSETS, atol=1e-12)
    # exact mode keeps the error in the offset
    exact = solve_offsets(raw, POSE, SIGNS, mode="exact")
    np.testing.assert_allclose(np.asarray(exact) - HORN_OFFSETS, np.asarray(SIGNS) * PLACEMENT_ERROR, atol=1e-12)
    # beyond 45° the snap picks the neighbouring quarter turn: the documented tolerance is real
    off = solve_offsets(servo_angles_at(POSE + 0.8), POSE, SIGNS)
    assert not np.allclose(off, HORN_OFFSETS)


def test_signs_from_a_positive_move():
    raw_a = servo_angles_at(POSE)
    raw_b = servo_angles_at(POSE + 0.3)
    assert detect_signs(raw_a, raw_b) == SIGNS
    with pytest.raises(FactrError, match=r"joint\(s\) \[3\] moved less"):
        moved = list(raw_b)
        moved[2] = raw_a[2]
        detect_signs(raw_a, moved)


def test_round_trip_file_and_launch_without_recalibration(emulator, tmp_path):
    cfg = emulator_config(emulator, tmp_path)
    place_near_calibration_pose(emulator)
    cal, path = calibrate_leader(cfg)
    assert path == tmp_path / "factr_leader.json"
    data = json.loads(path.read_text())
    assert data["leader_id"] == "factr_leader" and data["servo_ids"] == list(range(1, 9))
    np.testing.assert_allclose(data["offsets"], HORN_OFFSETS, atol=ct.RAD_PER_PULSE)
    assert data["signs"] == SIGNS and data["gripper_open"] == pytest.approx(2.0, abs=ct.RAD_PER_PULSE)
    assert Calibration.load(path) == cal
    # a later launch, the arm somewhere else: positions come out right without calibrating again
    target = POSE + np.array([1.2, -0.9, 0.5, 0.8, -1.4, 1.1, 2.5])  # up to 143° away from the pose
    set_arm_pose(emulator, target)
    leader = DynamixelLeader(cfg)
    leader.connect()
    np.testing.assert_allclose(leader.read().q, target, atol=ct.RAD_PER_PULSE)
    leader.close()


def test_a_whole_turn_away_after_power_up_is_resolved(emulator, tmp_path):
    cfg = emulator_config(emulator, tmp_path)
    set_arm_pose(emulator, POSE)
    calibrate_leader(cfg)
    target = POSE + np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0])
    set_arm_pose(emulator, target)
    emulator.servo(3).q -= 2 * math.pi  # the servo powered up reporting the same angle one turn lower
    leader = DynamixelLeader(cfg)
    leader.connect()
    q = leader.read().q
    leader.close()
    np.testing.assert_allclose(q, target, atol=ct.RAD_PER_PULSE)


def test_sign_detection_through_the_bus(emulator, tmp_path):
    cfg = emulator_config(emulator, tmp_path, joint_signs=None)
    set_arm_pose(emulator, POSE)
    steps = []

    def operator(message):
        steps.append(message)
        if len(steps) == 2:  # "move every joint in its positive direction"
            set_arm_pose(emulator, POSE + 0.3)

    cal, _ = calibrate_leader(cfg, find_signs=True, wait=operator)
    assert cal.signs == SIGNS and len(steps) == 2
    np.testing.assert_allclose(cal.offsets, HORN_OFFSETS, atol=ct.RAD_PER_PULSE)


def test_corrupt_or_foreign_files_are_clear_errors(tmp_path):
    path = tmp_path / "arm.json"
    path.write_text("{not json")
    with pytest.raises(FactrError, match="not readable JSON"):
        Calibration.load(path)
    path.write_text(json.dumps({"version": 99}))
    with pytest.raises(FactrError, match="unknown format"):
        Calibration.load(path)
    cal = Calibration("a", [1, 2, 3], ["XC330-T288-T"] * 3, [0.0, 0.0], [1, 1], [0.0, 0.0], gripper_open=0.0)
    with pytest.raises(FactrError, match=r"servo IDs \[1, 2, 3\], this arm \[1, 2, 4\]"):
        cal.check_matches("a", [1, 2, 4], ["XC330-T288-T"] * 3, path)
    with pytest.raises(FactrError, match="servo models"):
        cal.check_matches("a", [1, 2, 3], ["XM430-W210-T"] * 3, path)
    cal.check_matches("a", [1, 2, 3], ["XC330-T288-T"] * 3, path)
    with pytest.raises(FactrError, match="2 joint offsets, this arm 3 joints"):  # configured without the trigger
        cal.check_matches("a", [1, 2, 3], ["XC330-T288-T"] * 3, path, n_joints=3)


def test_config_signs_that_disagree_with_the_stored_calibration_are_refused(emulator, tmp_path):
    cfg = emulator_config(emulator, tmp_path)
    set_arm_pose(emulator, POSE)
    calibrate_leader(cfg)
    flipped = cfg.model_copy(update={"joint_signs": [-s for s in SIGNS]})
    with pytest.raises(FactrError, match="differ from the signs"):
        DynamixelLeader(flipped).connect()
    assert not any(s.torque_enabled for s in emulator.servos.values())
