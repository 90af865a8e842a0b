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


def test_replay_sends_the_recorded_actions_to_the_follower(tmp_path, capsys):
    cfg = _config(tmp_path)
    root = tmp_path / "ds"
    assert main(["record", str(cfg), "--set", "record.episodes=1"]) == 0
    capsys.readouterr()
    assert main(["replay", str(root), str(cfg), "--episode", "0"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["frames"] == 30 and result["feature"] == "action.sent"
    # Same arm, same targets: the replayed follower retraces the recorded follower states (up to frame
    # interpolation), wall contact included; the targets past the wall stay unreached, as when recording.
    assert result["max_state_error_rad"] < 0.03 and result["mean_state_error_rad"] < 0.01
    assert result["final_tracking_error_rad"] > 0.05
    assert main(["replay", str(root), str(cfg), "--episode", "5"]) == 2
    assert "episode 5 is not in" in capsys.readouterr().err


def test_unwritable_root_fails_before_the_session_starts(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    cfg = _config(tmp_path, root=blocker / "ds")
    assert main(["compose", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "cannot write the dataset at" in err and "record.root" in err
    assert not (tmp_path / "run" / "record_session.json").exists()


def wait_for_committed_episodes(root: Path, count: int, timeout_s: float = 90.0) -> None:
    """Until a recording in another process has committed `count` episodes (its metadata says so)."""
    deadline = time.monotonic() + timeout_s
    info = root / "meta" / "info.json"
    while time.monotonic() < deadline:
        if info.exists() and json.loads(info.read_text())["total_episodes"] >= count:
            return
        time.sleep(0.05)
    pytest.fail(f"the recording never committed {count} episodes")


def test_sigkill_during_recording_keeps_committed_episodes_and_resumes(tmp_path):
    cfg = _config(tmp_path)
    root = tmp_path / "ds"
    factr = Path(sys.executable).parent / "factr"
    proc = subprocess.Popen([str(factr), "compose", str(cfg), "--set", "record.episodes=1000"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_for_committed_episodes(root, 2)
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


def test_full_disk_is_refused_before_the_session_starts(tmp_path, capsys):
    cfg = _config(tmp_path)
    assert main(["compose", str(cfg), "--set", "record.min_free_mb=1e12"]) == 2
    err = capsys.readouterr().err
    assert "not enough free disk space" in err and "MB free" in err
    assert not (tmp_path / "run" / "record_session.json").exists()


def test_wall_clock_recording_runs_episodes_on_the_recorder_thread(tmp_path):
    cfg = _config(tmp_path)
    root = tmp_path / "wall_ds"
    assert main(["record", str(cfg), "--set", "teleop.clock=wall", "--set", "record.episodes=2",
                 "--set", "record.episode_time_s=0.5", "--set", "teleop.rate_hz=200",
                 "--set", f"record.root={root}"]) == 0
    ds = DatasetReader(root)
    assert ds.num_episodes == 2
    for ep in ds.episodes:
        assert 5 <= ep["length"] <= 16  # ~0.5 s at 30 fps, from a thread on a loaded machine
    session = json.loads((tmp_path / "run" / "record_session.json").read_text())
    assert session["telemetry"]["ticks"] > 100


def test_a_fault_mid_recording_drops_only_that_episode(tmp_path):
    """The follower stops answering during the second episode: the watchdog e-stops, the arms are left safe, the
    unfinished episode is dropped and the first one stays intact."""
    import sys as _sys

    from rich.console import Console

    _sys.path.insert(0, str(Path(__file__).parent))
    from doubles import SilentFollower, toy_rig
    from factr_api.config import load_job
    from factr_api.plugins import make_plugin_manager
    from factr_api.runtime.record import _record_sim, open_writer
    from factr_api.runtime.recorder import LockstepRecorder
    from factr_api.runtime.setup import fault_estop, make_session
    from factr_toy_arm.arm import ToyArmConfig

    registry = make_plugin_manager().registry
    job = load_job(_config(tmp_path), registry, ["teleop.safety.follower_lost_s=0.3", "teleop.safety.estop_signal=null"])
    follower = SilentFollower(ToyArmConfig(), t_fail=1.5)
    rig = toy_rig(follower=follower)
    writer = open_writer(job, rig)
    session = make_session(job, registry, rig)
    recorder = LockstepRecorder(writer, rig, job.record.fps)
    session.observers.append(recorder)
    try:
        session.connect()
        summary = _record_sim(job, session, recorder, Console(file=open(os.devnull, "w")))
    finally:
        session.estop.uninstall()
    assert summary["kept"] == 1
    assert session.supervisors[0].mode == "estopped" and follower.hold_calls >= 1
    assert np.all(rig.arms[0].leader.applied_torque == 0)
    trip = fault_estop(session)
    assert trip is not None and trip.exit_code == 4 and "silent" in str(trip)
    ds = DatasetReader(job.record.root)
    assert ds.num_episodes == 1 and ds.episodes[0]["length"] == 30
    assert len(list((job.record.root / "data").rglob("*.parquet"))) == 1


def test_sigterm_during_a_record_then_train_pipeline_saves_the_data_and_stops_the_pipeline(tmp_path):
    """A polite kill is a stop: the finished episodes stay, the arms end safe, and train never starts on them."""
    cfg = _config(tmp_path)
    with cfg.open("a") as f:
        f.write("train: {policy: {type: act, preset: cpu, use_force: false}, steps: 5, batch_size: 2}\n")
    root = tmp_path / "ds"
    factr = Path(sys.executable).parent / "factr"
    proc = subprocess.Popen([str(factr), "compose", str(cfg), "--set", "job=[record, train]",
                             "--set", "record.episodes=1000"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        wait_for_committed_episodes(root, 2)
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, out
    assert "record stopped by signal SIGTERM" in out and "not run: train" in out, out
    assert "Traceback" not in out
    n = DatasetReader(root).num_episodes
    assert n >= 2 and all(e["length"] == 30 for e in DatasetReader(root).episodes)
    session = json.loads((tmp_path / "run" / "record_session.json").read_text())
    assert session["record"]["kept"] == n
    assert not list((tmp_path / "run").rglob("*.pt")), "train ran after the stop"
