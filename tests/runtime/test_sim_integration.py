"""The runtime on the real simulation plugins: the sim FACTR leader (dynamic, full control law), the MuJoCo Panda
follower, a MuJoCo camera and a task whose scripted expert operates the leader."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

pytest.importorskip("factr_mujoco")
pytest.importorskip("factr_leader")
os.environ.setdefault("MUJOCO_GL", "egl")

from factr_api.cli.app import main  # noqa: E402
from factr_api.data import DatasetReader  # noqa: E402

CONFIG = """
job: record
seed: 1
output_dir: {out}
task: {{type: pivot}}
arms:
  - name: arm
    leader: {{type: sim, mode: dynamic}}
    follower: {{type: mujoco, arm: panda}}
    torque_terms: [{{type: gravity}}, {{type: null_space}}, {{type: force_feedback}}, {{type: friction}},
                   {{type: joint_limits}}]
cameras: [{{type: mujoco, name: front, width: 64, height: 64}}]
teleop: {{rate_hz: 500, live: false, operator_rate_hz: 100}}
record: {{root: {root}, episodes: 1, fps: 30, episode_time_s: 1.0, keep_only_success: false}}
"""


def test_sim_record_and_teleop_with_the_real_leader_and_follower(tmp_path):
    cfg = tmp_path / "pivot.yaml"
    cfg.write_text(CONFIG.format(out=tmp_path / "run", root=tmp_path / "ds"))
    assert main(["compose", str(cfg)]) == 0
    ds = DatasetReader(tmp_path / "ds")
    assert ds.num_episodes == 1 and ds.episodes[0]["length"] == 30
    assert ds.episodes[0]["object"] and ds.episodes[0]["success"] is False  # 1 s is too short to pivot
    ep = ds.episode(0)
    assert ep["observation.images.front"].shape == (30, 64, 64, 3)
    assert ep["observation.images.front"].std() > 5  # a rendered scene, not a blank frame
    assert ds.features["action"]["names"][-1] == "arm.gripper" and ds.features["action"]["shape"] == [8]
    assert ds.features["observation.effort"]["info"]["source"] == ["follower:mujoco.tau_ext"]
    # The expert moved the leader; the follower tracked what was sent.
    assert np.ptp(ep["action"][:, :7], axis=0).max() > 0.05
    assert np.abs(ep["observation.state"][-5:] - ep["action.sent"][-5:, :7]).max() < 0.2  # impedance lag in motion
    session = json.loads((tmp_path / "run" / "record_session.json").read_text())
    assert session["telemetry"]["ticks"] == 500
    assert "stale_follower" not in {t["guard"] for t in session["safety"]["trips"]}
    # The same config as a teleop session, half a second.
    assert main(["teleop", str(cfg), "--set", "teleop.duration_s=0.5"]) == 0
    teleop = json.loads((tmp_path / "run" / "teleop_session.json").read_text())
    assert teleop["telemetry"]["ticks"] == 250 and teleop["modes"] == {"arm": "streaming"}


def test_record_sim_example_bimanual_contract(tmp_path, capsys):
    """examples/record_sim.yaml with the documented overrides: bimanual box_lift, sim leaders, placo filter."""
    from pathlib import Path

    example = Path(__file__).parents[2] / "examples" / "record_sim.yaml"
    root = tmp_path / "ds"
    assert main(["compose", str(example), "--set", "record.episodes=1", "--set", f"record.root={root}",
                 "--set", "record.episode_time_s=0.4", "--set", "record.keep_only_success=false",
                 "--set", "teleop.live=false", "--set", f"output_dir={tmp_path / 'run'}",
                 "--set", "cameras.0.width=48", "--set", "cameras.0.height=48"]) == 0
    ds = DatasetReader(root)
    assert ds.num_episodes == 1 and ds.episodes[0]["length"] == 12
    assert ds.features["observation.state"]["shape"] == [14] and ds.features["action"]["shape"] == [16]
    assert ds.features["action"]["names"][-2:] == ["left.gripper", "right.gripper"]
    assert ds.features["observation.gripper"]["shape"] == [2]
    assert ds.episode(0)["observation.images.front"].shape == (12, 48, 48, 3)
    session = json.loads((tmp_path / "run" / "record_session.json").read_text())
    assert session["telemetry"]["stages_ms"]["collision"]["mean"] > 0  # the placo filter ran every tick
    assert session["modes"] == {"left": "streaming", "right": "streaming"}
    # Replaying the episode through the same safety path retraces the recorded follower states.
    capsys.readouterr()
    assert main(["replay", str(root), str(example), "--episode", "0", "--set", "cameras.0.width=48",
                 "--set", "cameras.0.height=48"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["frames"] == 12 and result["max_state_error_rad"] < 0.02


def test_emulated_dynamixel_leader_ends_torque_free_on_the_bus(tmp_path):
    """The Dynamixel leader's real code path (SDK, Protocol 2.0 packets to the emulator) in the lockstep session:
    torque goes on for streaming, and the e-stop path writes Torque Enable = 0 to every servo."""
    dxl_testing = pytest.importorskip("factr_dynamixel.testing")
    from factr_api.config import load_job
    from factr_api.plugins import make_plugin_manager
    from factr_api.runtime.setup import make_session

    cfg = tmp_path / "dxl.yaml"
    cfg.write_text(CONFIG.format(out=tmp_path / "run", root=tmp_path / "ds").replace(
        "leader: {type: sim, mode: dynamic}", "leader: {type: dynamixel_emulated}"))
    registry = make_plugin_manager().registry
    job = load_job(cfg, registry, ["teleop.safety.estop_signal=null"])
    session = make_session(job, registry)
    leader = session.rig.arms[0].leader
    try:
        session.connect()
        session.start()
        assert session.run(0.3) == "duration"
        assert dxl_testing.torque_enable_writes(leader.emulator, 1)
        before = len(dxl_testing.torque_enable_writes(leader.emulator, 0))
        session.estop.trigger("test e-stop")
        assert session.run(1.0) == "estop"
        assert len(dxl_testing.torque_enable_writes(leader.emulator, 0)) > before
        assert session.supervisors[0].mode == "estopped"
    finally:
        session.shutdown()
        session.rig.close()
        session.estop.uninstall()
