"""`factr compose` record jobs on the toy arm + toy leader (sim clock): dataset content, overrides, resume,
SIGKILL mid-recording, and unwritable roots refused before the session starts."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from factr_api.cli.app import main
from factr_api.data import DatasetReader

CONFIG = """
job: record
seed: 3
output_dir: {out}
arms:
  - name: arm
    leader: {{type: toy_leader, sweep_amplitude: 1.0}}
    follower: {{type: toy_arm}}
teleop: {{rate_hz: 500, live: false}}
record: {{root: {root}, episodes: 3, fps: 30, episode_time_s: 1.0}}
"""


def _config(tmp_path, root=None) -> Path:
    path = tmp_path / "record_toy.yaml"
    path.write_text(CONFIG.format(out=tmp_path / "run", root=root or tmp_path / "ds"))
    return path


def test_record_writes_episodes_with_sent_and_requested_actions(tmp_path):
    cfg = _config(tmp_path)
    root = tmp_path / "other_ds"
    assert main(["compose", str(cfg), "--set", "record.episodes=2", "--set", f"record.root={root}"]) == 0
    ds = DatasetReader(root)
    assert ds.num_episodes == 2 and [e["length"] for e in ds.episodes] == [30, 30]
    assert ds.features["observation.state"]["names"] == ["arm.joint1", "arm.joint2"]
    assert ds.features["observation.effort"]["info"]["unit"] == "N·m"
    ep = ds.episode(0)
    # The leader sweeps joint 1 past the toy arm's wall at 0.8 rad: the follower is stopped there and the
    # wall torque shows up as effort, while the leader's request keeps going.
    assert ep["action"][:, 0].max() > 0.85
    assert ep["observation.state"][:, 0].max() < ep["action"][:, 0].max()
    assert ep["observation.effort"][:, 0].min() < -1.0
    # Sent targets never move faster than the velocity limit (2 rad/s): frames are at most 17 ticks apart.
    assert np.abs(np.diff(ep["action.sent"][:, 0])).max() <= 2.0 * 17 * 0.002 + 1e-5
    session = json.loads((tmp_path / "run" / "record_session.json").read_text())
    assert session["telemetry"]["ticks"] == 1000 and "stages_ms" in session["telemetry"]
    # Resume appends.
    assert main(["compose", str(cfg), "--set", "record.episodes=1", "--set", f"record.root={root}"]) == 0
    assert DatasetReader(root).num_episodes == 3


def test_unwritable_root_fails_before_the_session_starts(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    cfg = _config(tmp_path, root=blocker / "ds")
    assert main(["compose", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "cannot write the dataset at" in err and "record.root" in err
    assert not (tmp_path / "run" / "record_session.json").exists()


def test_sigkill_during_recording_keeps_committed_episodes_and_resumes(tmp_path):
    cfg = _config(tmp_path)
    root = tmp_path / "ds"
    factr = Path(sys.executable).parent / "factr"
    proc = subprocess.Popen([str(factr), "compose", str(cfg), "--set", "record.episodes=1000"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            info = root / "meta" / "info.json"
            if info.exists() and json.loads(info.read_text())["total_episodes"] >= 2:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the recording never committed two episodes")
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    ds = DatasetReader(root)
    n = ds.num_episodes
    assert n >= 2 and all(e["length"] == 30 for e in ds.episodes)
    for i in range(n):
        assert ds.episode(i)["observation.state"].shape == (30, 2)
    assert main(["compose", str(cfg), "--set", "record.episodes=1"]) == 0
    ds = DatasetReader(root)
    assert ds.num_episodes == n + 1 and ds.episodes[-1]["episode_index"] == n
    assert not list(root.rglob(".*.partial"))
