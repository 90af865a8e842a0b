"""`factr calibrate` and `factr find-port` end to end through the CLI entry point."""

import json
import sys

import numpy as np
import pytest
import yaml

from factr_api.cli.app import main
from factr_dynamixel import control_table as ct
from factr_dynamixel.ports import detect_new_port
from factr_dynamixel.testing import HORN_OFFSETS, SIGNS, place_near_calibration_pose


def _leader_yaml(tmp_path, emulator, **extra):
    cfg = {"type": "dynamixel", "port": emulator.port, "leader_id": "bench_arm", "calibration_dir": str(tmp_path),
           "packet_timeout_ms": 40, "joint_signs": SIGNS, **extra}
    path = tmp_path / "leader.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_calibrate_writes_the_file_per_leader_id(emulator, tmp_path, capsys):
    place_near_calibration_pose(emulator)
    path = _leader_yaml(tmp_path, emulator)
    assert main(["calibrate", str(path), "--yes"]) == 0
    out = capsys.readouterr().out
    stored = json.loads((tmp_path / "bench_arm.json").read_text())
    assert "saved to" in out and "joint 2: offset +1.5708 rad, sign -1" in out
    np.testing.assert_allclose(stored["offsets"], HORN_OFFSETS, atol=ct.RAD_PER_PULSE)
    assert not any(s.torque_enabled for s in emulator.servos.values())


def test_calibrate_bad_input_is_one_message_and_exit_2(emulator, tmp_path, capsys):
    path = _leader_yaml(tmp_path, emulator, joint_signs=[1, 1])
    assert main(["calibrate", str(path), "--yes"]) == 2
    assert "joint_signs has 2 values but the arm has 7 joints" in capsys.readouterr().err
    path.write_text(yaml.safe_dump({"type": "sim"}))
    assert main(["calibrate", str(path), "--yes"]) == 2
    assert "calibrates a 'dynamixel' leader, not 'sim'" in capsys.readouterr().err
    assert main(["calibrate", str(tmp_path / "missing.yaml")]) == 2


def test_calibrate_reports_a_missing_port_as_a_device_error(tmp_path, capsys, emulator):
    path = _leader_yaml(tmp_path, emulator, port=str(tmp_path / "ttyUSB3"))
    assert main(["calibrate", str(path), "--yes"]) == 3
    assert "does not exist" in capsys.readouterr().err


def test_verbs_say_the_plugin_is_needed_when_it_is_missing(monkeypatch, tmp_path, capsys):
    for name in [m for m in sys.modules if m.startswith("factr_dynamixel")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "factr_dynamixel", None)  # import now fails as if not installed
    assert main(["find-port"]) == 2
    assert "pip install factr-dynamixel" in capsys.readouterr().err
    assert main(["calibrate", str(tmp_path / "x.yaml")]) == 2
    assert "pip install factr-dynamixel" in capsys.readouterr().err


def test_find_port_lists_and_probes(emulator, capsys):
    assert main(["find-port"]) == 0
    assert capsys.readouterr().out.strip()  # either ports or the "no serial ports" hint
    assert main(["find-port", "--probe", emulator.port]) == 0
    out = capsys.readouterr().out
    assert "ID   2  XM430-W210-T" in out and "ID   8  XC330-T288-T" in out


def test_detect_new_port_sees_the_adapter_appear_or_vanish():
    seen = iter([["/dev/ttyS0"], ["/dev/ttyS0"], ["/dev/ttyS0"], ["/dev/ttyS0", "/dev/ttyUSB0"]])
    assert detect_new_port(lambda: next(seen), sleep=lambda s: None) == ("added", "/dev/ttyUSB0")
    seen = iter([["/dev/ttyUSB1"], []])
    assert detect_new_port(lambda: next(seen), sleep=lambda s: None) == ("removed", "/dev/ttyUSB1")
    with pytest.raises(TimeoutError):
        detect_new_port(lambda: ["/dev/ttyS0"], timeout_s=1.0, sleep=lambda s: None)


def test_the_shipped_example_leader_config_is_valid():
    from pathlib import Path

    from factr_dynamixel.config import DynamixelLeaderConfig

    data = yaml.safe_load((Path(__file__).parents[1] / "examples" / "leader.yaml").read_text())
    cfg = DynamixelLeaderConfig.model_validate(data)
    assert cfg.declared_dof() == 7 and cfg.servo_models.count("XM430-W210-T") == 2


def test_calibrate_takes_the_leader_of_a_job(emulator, tmp_path, capsys):
    from factr_api.plugins import make_plugin_manager

    if not make_plugin_manager().registry.has("follower", "mujoco"):
        pytest.skip("needs a 7-joint follower type (factr-mujoco) for a valid job")
    place_near_calibration_pose(emulator)
    leader = {"type": "dynamixel", "port": emulator.port, "leader_id": "job_arm", "calibration_dir": str(tmp_path),
              "packet_timeout_ms": 40, "joint_signs": SIGNS}
    job = {"job": "teleop", "arms": [{"name": "right", "leader": leader, "follower": {"type": "mujoco", "arm": "panda"}}]}
    path = tmp_path / "job.yaml"
    path.write_text(yaml.safe_dump(job))
    assert main(["calibrate", str(path), "--arm", "0", "--yes", "--set", "arms.0.leader.leader_id=job_arm_b"]) == 0
    assert (tmp_path / "job_arm_b.json").exists()
    assert main(["calibrate", str(path), "--arm", "3", "--yes"]) == 2
    assert "--arm 3 does not exist" in capsys.readouterr().err
