"""MuJoCo follower benchmark; prints one JSON object.

- physics steps/s with the joint-impedance controller and tau_ext running (one Panda in free motion, one in
  contact pressing the table, two Pandas);
- render time per frame of the front camera at 96 / 128 / 224 px (offscreen EGL, shadows and MSAA off);
- scripted expert episodes per minute and success rate over seeded episodes on the train objects (pivot: one
  arm; box_lift: two arms), for each arm model asked for;
- real-time factor of a runtime-like loop: one arm commanded and read at 500 Hz, one 128 px camera at 30 fps
  (target >= 5x).

    MUJOCO_GL=egl .venv/bin/python benchmarks/sim.py                       # 20 episodes per task, Panda
    MUJOCO_GL=egl .venv/bin/python benchmarks/sim.py --episodes 4 --arms panda iiwa14
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from factr_mujoco.camera import MujocoCamera  # noqa: E402
from factr_mujoco.configs import BoxLiftConfig, MujocoCameraConfig, MujocoFollowerConfig, PivotConfig  # noqa: E402
from factr_mujoco.follower import MujocoFollower  # noqa: E402
from factr_mujoco.ik import ArmIK, down_rotation  # noqa: E402
from factr_mujoco.tasks.box_lift import BoxLiftTask  # noqa: E402
from factr_mujoco.tasks.pivot import PivotTask  # noqa: E402
from factr_mujoco.tasks.rollout import run_expert_episode  # noqa: E402
from factr_mujoco.world import MujocoWorld  # noqa: E402


def steps_per_s(world, seconds: float = 2.0) -> float:
    n = int(round(seconds / world.physics_dt))
    t0 = time.perf_counter()
    for _ in range(n):
        world.step()
    return n / (time.perf_counter() - t0)


def physics(arm: str) -> dict:
    free = MujocoFollower(MujocoFollowerConfig(arm=arm))
    free.connect()
    free.command(free.read().q + 0.3)
    pressing = MujocoFollower(MujocoFollowerConfig(arm=arm))
    pressing.connect()
    pressing.command(ArmIK(pressing.world, 0).solve(pressing.read().q, [0.45, 0.0, -0.01], down_rotation(0), 300),
                     gripper=1.0)
    pressing.advance(1.0)
    two = MujocoWorld(task=BoxLiftTask(BoxLiftConfig()))
    for i in range(2):
        two.add_arm(i, MujocoFollowerConfig(arm=arm))
    two.reset(0)
    return {
        "physics_dt_s": free.world.physics_dt,
        "one_arm_free_motion": round(steps_per_s(free.world)),
        "one_arm_pressing_table": round(steps_per_s(pressing.world)),
        "contacts_while_pressing": int(pressing.world.data.ncon),
        "two_arms_box_scene": round(steps_per_s(two)),
    }


def render_ms(sizes=(96, 128, 224), frames: int = 60) -> dict:
    task = PivotTask(PivotConfig())
    world = MujocoWorld(task=task)
    world.add_arm(0, MujocoFollowerConfig())
    world.reset(0)
    out = {}
    for s in sizes:
        cam = MujocoCamera(MujocoCameraConfig(name="front", width=s, height=s), world)
        cam.read()  # renderer creation is not part of a frame
        t0 = time.perf_counter()
        for _ in range(frames):
            world.step()  # a new state each frame, as in a session
            cam.read()
        out[f"{s}px"] = round(1000 * (time.perf_counter() - t0) / frames, 3)
    return out


def episodes(task_name: str, arm: str, n: int) -> dict:
    task = PivotTask(PivotConfig()) if task_name == "pivot" else BoxLiftTask(BoxLiftConfig())
    world = MujocoWorld(task=task)
    for i in range(task.arms):
        world.add_arm(i, MujocoFollowerConfig(arm=arm))
    train = task.object_set("train")
    successes, sim_s = 0, 0.0
    t0 = time.perf_counter()
    for k in range(n):
        r = run_expert_episode(world, task, seed=k, variant=train[k % len(train)])
        successes += r.success
        sim_s += r.duration_s
    wall = time.perf_counter() - t0
    return {"episodes": n, "success_rate": successes / n, "episodes_per_min": round(60 * n / wall, 1),
            "mean_episode_sim_s": round(sim_s / n, 2), "realtime_factor": round(sim_s / wall, 2)}


def realtime_factor(seconds: float = 10.0) -> dict:
    """Runtime-like loop: 500 Hz command + read of one arm, world advanced one tick, a 128 px frame at 30 fps."""
    task = PivotTask(PivotConfig())
    ctx_world = MujocoWorld(task=task)
    f = MujocoFollower(MujocoFollowerConfig(), ctx_world, 0)
    f.connect()
    cam = MujocoCamera(MujocoCameraConfig(name="front", width=128, height=128), ctx_world)
    cam.read()
    home = f.read().q
    tick, frame_period, next_frame = 0.002, 1.0 / 30.0, 0.0
    t0 = time.perf_counter()
    t = 0.0
    while t < seconds:
        f.command(home + 0.3 * np.sin(2 * np.pi * 0.25 * t) * np.array([1, 0.5, 0, 0.5, 0, 0.5, 1.0]))
        f.read()
        ctx_world.advance(tick)
        t = ctx_world.sim_time
        if t >= next_frame:
            cam.read()
            next_frame += frame_period
    wall = time.perf_counter() - t0
    return {"sim_s": round(t, 2), "wall_s": round(wall, 2), "realtime_factor": round(t / wall, 2),
            "target": 5.0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=20, help="seeded expert episodes per task and arm")
    ap.add_argument("--arms", nargs="+", default=["panda"], choices=["panda", "iiwa14"])
    args = ap.parse_args()
    result = {
        "benchmark": "sim",
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
                    "load_avg_1min": os.getloadavg()[0], "mujoco_gl": os.environ.get("MUJOCO_GL")},
        "physics_steps_per_s": {arm: physics(arm) for arm in args.arms},
        "render_ms_per_frame": render_ms(),
        "realtime_one_arm_128px_30fps": realtime_factor(),
        "scripted_experts": {f"{task}/{arm}": episodes(task, arm, args.episodes)
                             for arm in args.arms for task in ("pivot", "box_lift")},
    }
    import mujoco

    result["machine"]["mujoco"] = mujoco.__version__
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
