"""Benchmark: the Franka follower's 1 kHz path and the cameras' read path.

- `controller_tick_us`: one control tick's math in the control process (interpolator sample + rate limiter +
  joint-impedance law), pure numpy, median/p99 — the budget is 1000 µs, most of which belongs to the network.
- `parent_command_us` / `parent_read_us`: what the teleop loop pays per `command()` / `read()` while the control
  process streams against franky-sim (a simulated robot speaking the real FCI protocol on 127.0.0.1).
- `sim_tick_rate_hz`: control ticks per second achieved against franky-sim (bounded by how fast the simulator
  runs on this machine, not by the follower; a real robot paces it at exactly 1000 Hz).
- `camera_read_us`: `read()` on the synthetic camera while its capture thread runs at 30 fps.

    .venv/bin/python benchmarks/franka_follower.py [--ticks 20000] [--seconds 3] [--no-sim]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _stats(samples_s) -> dict:
    us = np.asarray(samples_s) * 1e6
    return {"median": round(float(np.median(us)), 2), "p99": round(float(np.percentile(us, 99)), 2), "n": len(us)}


def controller_tick(ticks: int) -> dict:
    from factr_franka.impedance import JointImpedanceLaw
    from factr_franka.limits import PANDA
    from factr_franka.rate_limiter import MotionState, TargetInterpolator, limit_rate

    limits = PANDA.scaled(0.9, 0.5, 0.2)
    law = JointImpedanceLaw([600] * 4 + [250, 150, 50], [50] * 4 + [30, 25, 15], limits)
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.785])
    interp, ref = TargetInterpolator(q0, 0.0), MotionState.at_rest(q0)
    rng = np.random.default_rng(0)
    targets = q0 + 0.2 * np.sin(np.arange(ticks)[:, None] * 0.002 + rng.uniform(0, 6, 7))
    q, dq, times = q0.copy(), np.zeros(7), []
    for k in range(ticks):
        t = k * 0.001
        start = time.perf_counter()
        if k % 2 == 0:
            interp.push(targets[k], t)
        ref = limit_rate(limits, interp.sample(t), ref, 0.001, interp.velocity(t))
        law(ref, q, dq, 0.001)
        times.append(time.perf_counter() - start)
        q = ref.q  # a perfectly tracking arm: the math's cost does not depend on the arm
    return _stats(times)


def against_sim(seconds: float) -> dict:
    sys.path.insert(0, str(ROOT / "plugins/followers/franka/tests"))
    from franka_test_helpers import make_follower

    server = subprocess.Popen([sys.executable, str(ROOT / "plugins/followers/franka/tests/franky_sim_server.py")],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        if server.stdout.readline().strip() != "READY":
            return {"error": "franky-sim did not start"}
        arm = make_follower()
        arm.connect()
        q0 = arm.read().q
        cmd, rd = [], []
        ticks0, t0 = arm.control_ticks, time.monotonic()
        while time.monotonic() - t0 < seconds:
            target = q0 + 0.1 * np.sin(time.monotonic() - t0)
            a = time.perf_counter()
            arm.command(target)
            b = time.perf_counter()
            arm.read()
            c = time.perf_counter()
            cmd.append(b - a)
            rd.append(c - b)
            time.sleep(0.002)
        rate = (arm.control_ticks - ticks0) / (time.monotonic() - t0)
        arm.close()
        return {"parent_command_us": _stats(cmd), "parent_read_us": _stats(rd), "sim_tick_rate_hz": round(rate, 1)}
    finally:
        server.kill()
        server.wait()


def camera_read(seconds: float) -> dict:
    from factr_opencv_camera.synthetic import SyntheticCamera

    cam = SyntheticCamera(SyntheticCamera.Config(name="front", width=224, height=224, fps=30))
    cam.connect()
    times, first = [], cam.read().index
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        a = time.perf_counter()
        cam.read()
        times.append(time.perf_counter() - a)
        time.sleep(0.002)
    frames = cam.read().index - first
    cam.close()
    return {"camera_read_us": _stats(times), "camera_fps": round(frames / seconds, 1)}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--ticks", type=int, default=20000)
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--no-sim", action="store_true")
    args = parser.parse_args()
    out = {"benchmark": "franka_follower", "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                                                       "load_avg_1m": round(os.getloadavg()[0], 2)}}
    out["controller_tick_us"] = controller_tick(args.ticks)
    if not args.no_sim:
        out.update(against_sim(args.seconds))
    out.update(camera_read(args.seconds))
    print(json.dumps(out))


if __name__ == "__main__":
    main()
