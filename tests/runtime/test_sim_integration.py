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


def test_record_sim_example_bimanual_contract(tmp_path):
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
