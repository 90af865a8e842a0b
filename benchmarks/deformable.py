"""Deformable MuJoCo tasks (fruit_pick_place, rolling_dough): scripted-expert success over seeded episodes, and
simulation speed with the soft body in the scene. Prints one JSON object.

    MUJOCO_GL=egl .venv/bin/python benchmarks/deformable.py --episodes 20 --sets train

Real-time factors are simulated seconds per wall second and per CPU second of this (single-threaded) process;
the CPU figure is the one-core speed, the wall figure depends on the machine's load.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")


def _task(name):
    from factr_mujoco_deformable.configs import FruitPickPlaceConfig, RollingDoughConfig
    from factr_mujoco_deformable.dough import RollingDoughTask
    from factr_mujoco_deformable.fruit import FruitPickPlaceTask

    return {"fruit_pick_place": lambda: FruitPickPlaceTask(FruitPickPlaceConfig()),
            "rolling_dough": lambda: RollingDoughTask(RollingDoughConfig())}[name]()


ARM = "panda"


def _world(task):
    from factr_mujoco.configs import MujocoFollowerConfig
    from factr_mujoco.world import MujocoWorld

    world = MujocoWorld(task=task)
    world.add_arm(0, MujocoFollowerConfig(arm=ARM))
    return world


def physics_speed(name: str, seconds: float = 2.0) -> dict:
    """Arm holding (controller running), the soft object resting on the table: no expert, no rendering."""
    import numpy as np

    task = _task(name)
    world = _world(task)
    task.reset(world, np.random.default_rng(0), task.default_variant())
    world.advance(0.2)
    w0, c0 = time.perf_counter(), time.process_time()
    world.advance(seconds)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    steps = seconds / world.physics_dt
    frame_s = None
    try:
        world.render("front", 128, 128)
        r0 = time.perf_counter()
        for _ in range(10):
            world.render("front", 128, 128)
        frame_s = (time.perf_counter() - r0) / 10
    except Exception as exc:  # no GL on this machine: speed without cameras only
        frame_s = f"render unavailable: {exc}"
    return {"nv": int(world.model.nv), "flex_vertices": int(world.model.nflexvert),
            "flex_elements": int(world.model.nflexelem), "steps_per_s_wall": steps / wall,
            "steps_per_s_cpu": steps / cpu, "rtf_wall": seconds / wall, "rtf_cpu": seconds / cpu,
            "render_128px_s": frame_s}


def expert_episodes(name: str, sets: list[str], episodes: int) -> dict:
    from factr_mujoco.tasks.rollout import run_expert_episode

    task = _task(name)
    world = _world(task)
    out = {}
    for set_name in sets:
        for variant in task.object_set(set_name):
            wins, sim, wall, cpu, extra = 0, 0.0, 0.0, 0.0, []
            for seed in range(episodes):
                w0, c0 = time.perf_counter(), time.process_time()
                r = run_expert_episode(world, task, seed, variant)
                wall += time.perf_counter() - w0
                cpu += time.process_time() - c0
                sim += r.duration_s
                wins += bool(r.success)
                if name == "fruit_pick_place":
                    extra.append({"peak_grasp_force_n": round(task.peak_grasp_force, 2),
                                  "peak_compression_mm": round(1e3 * task.peak_compression, 2),
                                  "damaged": task.damaged})
                else:
                    extra.append({"roll_time_s": round(task.roll_time, 2), "rolled_rad": round(task.rolled_angle, 2),
                                  "peak_press_force_n": round(task.peak_press_force, 2), "smashed": task.smashed})
            out[f"{set_name}/{variant.name}"] = {
                "episodes": episodes, "successes": wins, "success_rate": wins / episodes,
                "mean_episode_sim_s": sim / episodes, "rtf_wall": sim / wall, "rtf_cpu": sim / cpu,
                "episodes_per_min_wall": 60 * episodes / wall,
                "damage_limit_mm": round(1e3 * task.damage_limit(), 2), "per_episode": extra}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--sets", nargs="+", default=["train"])
    ap.add_argument("--tasks", nargs="+", default=["fruit_pick_place", "rolling_dough"])
    ap.add_argument("--arm", default="panda", choices=["panda", "iiwa14"])
    args = ap.parse_args()
    global ARM
    ARM = args.arm
    import mujoco

    result = {"benchmark": "deformable", "arm": ARM, "mujoco": mujoco.__version__, "cpu_count": os.cpu_count(),
              "load_avg_start": os.getloadavg()}
    for name in args.tasks:
        result[name] = {"physics": physics_speed(name), "expert": expert_episodes(name, args.sets, args.episodes)}
    result["load_avg_end"] = os.getloadavg()
    print(json.dumps(result))


if __name__ == "__main__":
    main()
