"""The whole hardware path in one wall-clock teleop session: the Dynamixel leader on its servo emulator (real
dynamixel-sdk over a pty) drives the Franka follower on franky-sim (real pylibfranka over FCI on 127.0.0.1),
through the runtime's safety supervisor, with a synthetic camera in the rig."""

import numpy as np
import pytest

pytest.importorskip("pylibfranka")
pytest.importorskip("franky_sim")  # the simulated robot (pip install franky-sim)

pytest.importorskip("factr_dynamixel")
pytest.importorskip("factr_opencv_camera")

from factr_api.config.compose import validate_job  # noqa: E402
from factr_api.plugins import make_plugin_manager  # noqa: E402
from factr_api.runtime.setup import fault_estop, make_session  # noqa: E402

FRANKY_HOME = np.array([0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785])


def test_dynamixel_leader_drives_the_franka_follower(sim_server, tmp_path):
    from factr_dynamixel.emulator import DynamixelEmulator
    from factr_dynamixel.testing import calibrate_on, factr_specs, set_arm_pose

    registry = make_plugin_manager().registry
    if not registry.has("leader", "dynamixel"):
        pytest.skip("factr-dynamixel is not installed")
    sim_server()
    emu = DynamixelEmulator(factr_specs(), realtime=True).start()
    try:
        # generous watchdogs: this checks the path, not timing on a loaded CI machine
        leader_cfg = calibrate_on(emu, str(tmp_path), watchdog_ms=1000)
        # the operator holds the leader a little away from where the follower is
        pose = FRANKY_HOME + np.array([0.1, -0.1, 0.05, 0.1, -0.1, 0.1, 0.1])
        set_arm_pose(emu, pose)
        job = validate_job({
            "job": "teleop",
            "arms": [{
                "name": "arm",
                "leader": leader_cfg.model_dump(),
                "follower": {"type": "franka", "robot_ip": "127.0.0.1", "realtime": "ignore", "watchdog_s": 2.0},
                "torque_terms": [],  # a weightless emulated leader: no torque, so it stays where it was put
            }],
            "cameras": [{"type": "synthetic", "name": "front", "width": 32, "height": 32, "fps": 30}],
            "teleop": {"rate_hz": 200, "clock": "wall", "live": False, "duration_s": 3.0,
                       "safety": {"estop_signal": None, "follower_lost_s": 5.0, "stale_leader_s": 1.0,
                                  "stale_follower_s": 1.0}},
        }, registry)
        session = make_session(job, registry)
        try:
            session.connect()
            session.start()
            reason = session.run(3.0)
            fault = fault_estop(session)
            follower = session.rig.arms[0].follower
            reached = follower.read().q
            frame = session.rig.cameras[0].read()
        finally:
            session.shutdown()
            problems = session.rig.close()
            session.estop.uninstall()
    finally:
        emu.stop()
    assert problems == [] and fault is None
    assert reason == "duration"  # not an e-stop: no safety guard tripped on the way
    np.testing.assert_allclose(reached, pose, atol=0.03)  # the follower went where the leader is
    assert frame.image.shape == (32, 32, 3)
