"""Replaying a recorded episode: its actions, interpolated to the haptic rate, go to the followers through the
same safety supervisor as teleoperation (start-up alignment, step clamp, joint limits). In simulation the task is
reset with the episode's object and seed first, and the result says whether the replay succeeds too."""

from __future__ import annotations

import numpy as np

from factr_api.data import DatasetReader
from factr_api.errors import ConfigError, FactrError
from factr_api.runtime.build import build_rig
from factr_api.runtime.clock import SimClock, WallClock
from factr_api.runtime.operator import sim_world_of
from factr_api.runtime.session import all_simulated, sim_worlds
from factr_api.safety import ArmSupervisor, SoftEStop, TripLog, make_safe
from factr_api.types import LeaderState


def split_actions(ds: DatasetReader, feature: str, rig) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """Per arm of `rig` (matched by name): (joint targets (T, dof), gripper (T,) or None) from `feature`."""
    if feature not in ds.features:
        raise FactrError(f"dataset has no feature '{feature}'; it has {sorted(ds.features)}")
    names = ds.features[feature]["names"] or []
    out = []
    for arm in rig.arms:
        cols = [names.index(f"{arm.name}.{j}") for j in arm.follower.joint_names if f"{arm.name}.{j}" in names]
        if len(cols) != arm.follower.dof:
            raise ConfigError("arms", f"arm '{arm.name}' ({arm.follower.dof} joints) is not in the dataset's "
                                      f"'{feature}' columns {names}")
        grip = names.index(f"{arm.name}.gripper") if f"{arm.name}.gripper" in names else None
        out.append((cols, grip))
    return out


def replay(job, registry, dataset, episode: int, feature: str = "action.sent", console=None) -> dict:
    ds = DatasetReader(dataset)
    if not 0 <= episode < ds.num_episodes:
        raise FactrError(f"episode {episode} is not in {dataset} (it has {ds.num_episodes})")
    meta = ds.episodes[episode]
    data = ds.episode(episode, features=[feature, "observation.state"])
    rig = build_rig(job, registry, with_leaders=False, with_cameras=False)
    layout = split_actions(ds, feature, rig)
    dt = 1.0 / job.teleop.rate_hz
    simulated = all_simulated(rig)
    clock = SimClock(dt) if simulated else WallClock(dt)
    worlds = sim_worlds(rig) if simulated else []
    trips = TripLog()
    estop = SoftEStop()
    estop.install_signal(job.teleop.safety.estop_signal)
    try:
        for arm in rig.arms:
            arm.follower.connect()
        world = sim_world_of(rig)
        if rig.task is not None:
            variants = {v.name: v for name in ("train", "test") for v in _safe_set(rig.task, name)}
            variant = variants.get(meta.get("object")) or next(iter(variants.values()))
            rig.task.reset(world, np.random.default_rng(int(meta.get("seed") or 0)), variant)
        if simulated:
            clock.set(max(w.sim_time for w in worlds))
        sups = []
        for arm in rig.arms:
            f = arm.follower
            sup = ArmSupervisor(arm.name, job.teleop.safety, dt, f.joint_lower, f.joint_upper, f.velocity_limits,
                                np.zeros(f.dof), 0.0, trips)
            sup.start(clock.now(), f.read().q)
            sups.append(sup)
        collision = None
        if len(rig.arms) == 2 and job.teleop.collision.enabled:  # replayed arms keep apart as teleoperated ones
            from factr_api.safety.collision import BimanualCollisionFilter

            collision = BimanualCollisionFilter.for_rig(rig, job.teleop.collision, dt)
            collision.reset([s.target for s in sups])
        actions = data[feature].astype(float)
        frame_t = np.arange(len(actions)) / ds.fps
        t0 = clock.now()
        errors, state_errors = [], []
        recorded = data["observation.state"].astype(float)
        state_layout = split_actions(ds, "observation.state", rig)
        # Play the episode, then hold the last action for 0.5 s so the arm can settle on it.
        while clock.now() - t0 < frame_t[-1] + 0.5 and not estop.triggered:
            t = clock.now()
            row = np.array([np.interp(t - t0, frame_t, actions[:, k]) for k in range(actions.shape[1])])
            targets = [sup.follower_target(t, LeaderState(t=t, q=row[cols], dq=np.zeros(len(cols))))
                       for sup, (cols, _) in zip(sups, layout)]
            if collision is not None and all(x is not None for x in targets):
                targets = collision(targets)
                for sup, target in zip(sups, targets):
                    sup.target = target.copy()
            for arm, target, (cols, grip) in zip(rig.arms, targets, layout):
                if target is not None:
                    g = float(row[grip]) if grip is not None and arm.follower.has_gripper else None
                    arm.follower.command(target, g, t=t)
            if rig.task is not None:
                rig.task.update(world, t)
            for w in worlds:
                w.advance(dt)
            qs = [a.follower.read().q for a in rig.arms]
            errors.append(max(float(np.max(np.abs(q - row[c]))) for q, (c, _) in zip(qs, layout)))
            if t - t0 <= frame_t[-1]:
                rec = np.array([np.interp(t - t0, frame_t, recorded[:, k]) for k in range(recorded.shape[1])])
                state_errors.append(max(float(np.max(np.abs(q - rec[c]))) for q, (c, _) in zip(qs, state_layout)))
            clock.wait_next()
        result = {"episode": episode, "frames": len(actions), "feature": feature,
                  "max_tracking_error_rad": float(np.max(errors)) if errors else 0.0,
                  "final_tracking_error_rad": float(errors[-1]) if errors else 0.0,
                  # how far the replayed follower strays from the follower states recorded in the episode
                  "max_state_error_rad": float(np.max(state_errors)) if state_errors else 0.0,
                  "mean_state_error_rad": float(np.mean(state_errors)) if state_errors else 0.0,
                  "recorded_success": meta.get("success"), "trips": [t.guard for t in trips.trips]}
        if rig.task is not None:
            result["replay_success"] = bool(rig.task.success(world))
        return result
    finally:
        make_safe(rig.arms)
        rig.close()
        estop.uninstall()


def _safe_set(task, name):
    try:
        return task.object_set(name)
    except Exception:
        return []
